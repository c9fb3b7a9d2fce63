"""Write a run's results into its folder, atomically, refusing to overwrite unless forced.

The plots and reports derived from them (``plots/``, ``report.md``, ``report.html``) are then
rendered from the written files (:mod:`dadyn.report.render`); they are always replaced.
:data:`COMPLETE_FILE` is written last of all: a folder without it is an interrupted run's,
which a rerun rewrites without ``--force`` (or continues from its checkpoints with
``--resume``); a complete one is only replaced with ``--force``. The training checkpoints
(:data:`~dadyn.checkpoint.CHECKPOINT_DIR`) are removed just before the marker: a complete run
has nothing left to resume. The marker holds the SHA-256 of every file but the rendered ones
(:func:`dadyn.integrity.marker_problem` checks them), and ``manifest.json`` that of each result
file written before it.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import torch

from dadyn.atomic import atomic_write_bytes, atomic_write_text, exists_error
from dadyn.checkpoint import CHECKPOINT_DIR, remove_checkpoints
from dadyn.evaluate import yardsticks_of
from dadyn.experiment import Results
from dadyn.integrity import COMPLETE_FILE, sha256_file, write_marker
from dadyn.report.manifest import manifest
from dadyn.report.render import PLOTS_DIR, render_report
from dadyn.report.saved import STD_PREFIX, TRACKS_FILE
from dadyn.report.tables import YARDSTICK_NAMES, markdown_table

RESULT_FILES = (
    "results.json",
    "results.csv",
    "results_per_recording.csv",
    "results.md",
    "weights.pt",
    "predictions.npz",
    "embeddings.npz",
    "manifest.json",
)

RENDERED: tuple[str, ...] = (PLOTS_DIR, "report.md", "report.html", "dead_reckoning.json")
"""What :func:`~dadyn.report.render.render_report` draws from the other files (and ``dadyn
report`` draws again): listed in :data:`COMPLETE_FILE`, not hashed."""

__all__ = ["COMPLETE_FILE", "RENDERED", "RESULT_FILES", "is_complete", "write_run"]


def is_complete(out: Path) -> bool:
    """Whether ``out`` holds a finished run: its completion marker is there."""
    return (out / COMPLETE_FILE).is_file()


def _write_tracks(results: Results, path: Path) -> None:
    """``tracks.npz``: ``<column>/<recording>`` for every column of each recording's track."""
    buf = io.BytesIO()
    np.savez_compressed(
        buf,
        **{
            f"{col}/{rid}": table[col].to_numpy(np.float64)
            for rid, table in results.tracks.items()
            for col in table.columns
        },
    )
    atomic_write_bytes(path, buf.getvalue(), force=True)


def _yardstick_markdown(results: Results) -> str:
    """The table against the labels, then against each other yardstick the run scored."""
    parts = [markdown_table(results.table)]
    for y in yardsticks_of(results.table):
        if y != "labels":
            parts += [
                f"\nAgainst the {YARDSTICK_NAMES[y]}:\n\n",
                markdown_table(results.table, yardstick=y),
            ]
    return "".join(parts)


def _write_arrays(results: Results, out: Path) -> None:
    """``predictions.npz`` (each row's estimates and, where it has them, stds, per recording)
    and ``embeddings.npz``."""
    buf = io.BytesIO()
    np.savez_compressed(
        buf,
        **{
            f"{m}/{rid}": arr
            for m, recs in results.predictions.items()
            for rid, arr in recs.items()
        },
        **{
            f"{STD_PREFIX}{m}/{rid}": arr
            for m, recs in results.stds.items()
            for rid, arr in recs.items()
        },
    )
    atomic_write_bytes(out / "predictions.npz", buf.getvalue(), force=True)
    buf = io.BytesIO()
    np.savez_compressed(buf, **results.embeddings)
    atomic_write_bytes(out / "embeddings.npz", buf.getvalue(), force=True)


def _start_writing(out: Path, force: bool) -> None:
    """Create ``out`` and remove its completion marker; refuse a complete run without
    ``force``."""
    out.mkdir(parents=True, exist_ok=True)
    if is_complete(out) and not force:
        taken = [out / f for f in RESULT_FILES if (out / f).exists()]
        raise exists_error(*(taken or [out / COMPLETE_FILE]))
    (out / COMPLETE_FILE).unlink(missing_ok=True)


def write_run(
    results: Results,
    out: Path,
    *,
    force: bool = False,
    wall_time: float = 0.0,
    render: bool = True,
) -> Path:
    """Write table, per-recording metrics, predictions, weights, the target test recordings'
    tracks (:data:`~dadyn.report.saved.TRACKS_FILE`, always; empty without poses) and manifest
    into ``out``.

    Then render the plots and reports from the written files (:func:`render_report`; with
    ``render=False`` not, as for a comparison's cells, whose report ``dadyn report CELL``
    renders on demand), remove the training checkpoints, and last write the completion marker
    :data:`COMPLETE_FILE`. A folder without the marker (an interrupted run's) is rewritten; a
    complete one only with ``force``.

    Raises
    ------
    FileExistsError
        ``out`` holds a complete run and ``force`` is false.
    """
    _start_writing(out, force)
    cfg = results.config.model_dump(mode="json")
    payload = {
        "models": results.table.to_dict(orient="records"),
        "per_recording": results.per_recording.to_dict(orient="records"),
        "histories": {k: h.losses for k, h in results.histories.items()},
        "diagnostics": results.diagnostics,
        "dataset": results.dataset_summary,
        "label_noise_floor": results.label_noise,
        "scored_recordings": results.scored,
        "rows": results.row_specs,
        "wall_time_s": wall_time,
    }
    atomic_write_text(out / "results.json", json.dumps(payload, indent=2) + "\n", force=True)
    atomic_write_text(out / "results.csv", results.table.to_csv(index=False), force=True)
    atomic_write_text(
        out / "results_per_recording.csv", results.per_recording.to_csv(index=False), force=True
    )
    title = (
        f"# {cfg['source']['name']} → {cfg['target']['name']}, aligner {cfg['aligner']['name']}"
        f", encoder {cfg['encoder']['name']}, seed {cfg['seed']}\n\n"
        "RMSE and MAE on the target's test recordings, averaged over recordings "
        "(m/s for vx, vy; rad/s for wz).\n\n"
    )
    atomic_write_text(out / "results.md", title + _yardstick_markdown(results), force=True)
    buf = io.BytesIO()
    torch.save(results.weights, buf)
    atomic_write_bytes(out / "weights.pt", buf.getvalue(), force=True)
    _write_arrays(results, out)
    _write_tracks(results, out / TRACKS_FILE)
    written = sorted({*RESULT_FILES, TRACKS_FILE} - {"manifest.json"})
    hashes = {f: sha256_file(out / f) for f in written}
    man = manifest(
        cfg,
        seed=results.config.seed,
        extra={"wall_time_s": wall_time, "sha256": hashes, "estimators": results.sizes},
    )
    atomic_write_text(out / "manifest.json", json.dumps(man, indent=2) + "\n", force=True)
    if render:
        render_report(out)
    remove_checkpoints(out / CHECKPOINT_DIR)
    write_marker(out, unhashed=RENDERED)
    return out
