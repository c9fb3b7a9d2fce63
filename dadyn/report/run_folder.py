"""Write a run's results into its folder, atomically, refusing to overwrite unless forced.

The folder's file names are :class:`~dadyn.run_folder.RunFolder`'s. The plots and reports
derived from them (``plots/``, ``report.md``, ``report.html``) are then rendered from the
written files (:mod:`dadyn.report.render`); they are always replaced. The completion marker
(``complete.json``) is written last of all: a folder without it is an interrupted run's,
which a rerun rewrites without ``--force`` (or continues from its checkpoints with
``--resume``); a complete one is only replaced with ``--force``. The training checkpoints
(``checkpoints/``) are removed just before the marker: a complete run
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
from dadyn.checkpoint import remove_checkpoints
from dadyn.evaluate import yardsticks_of
from dadyn.experiment import Results
from dadyn.integrity import sha256_file, write_marker
from dadyn.report.manifest import manifest
from dadyn.report.render import render_report
from dadyn.report.saved import STD_PREFIX
from dadyn.report.tables import YARDSTICK_NAMES, markdown_table
from dadyn.run_folder import RunFolder

__all__ = ["write_run"]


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


def _write_arrays(results: Results, folder: RunFolder) -> None:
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
    atomic_write_bytes(folder.predictions, buf.getvalue(), force=True)
    buf = io.BytesIO()
    np.savez_compressed(buf, **results.embeddings)
    atomic_write_bytes(folder.embeddings, buf.getvalue(), force=True)


def _start_writing(folder: RunFolder, force: bool) -> None:
    """Create the folder and remove its completion marker; refuse a complete run without
    ``force``."""
    folder.path.mkdir(parents=True, exist_ok=True)
    if folder.is_complete() and not force:
        taken = [folder.path / f for f in folder.RESULT_FILES if (folder.path / f).exists()]
        raise exists_error(*(taken or [folder.complete_marker]))
    folder.complete_marker.unlink(missing_ok=True)


def write_run(
    results: Results,
    out: Path,
    *,
    force: bool = False,
    wall_time: float = 0.0,
    render: bool = True,
) -> Path:
    """Write table, per-recording metrics, predictions, weights, the target test recordings'
    tracks (``tracks.npz``, always; empty without poses) and manifest
    into ``out``.

    Then render the plots and reports from the written files (:func:`render_report`; with
    ``render=False`` not, as for a comparison's cells, whose report ``dadyn report CELL``
    renders on demand), remove the training checkpoints, and last write the completion marker
    (:meth:`~dadyn.run_folder.RunFolder.is_complete`). A folder without the marker (an
    interrupted run's) is rewritten; a complete one only with ``force``.

    Raises
    ------
    FileExistsError
        ``out`` holds a complete run and ``force`` is false.
    """
    folder = RunFolder(out)
    _start_writing(folder, force)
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
    atomic_write_text(folder.results_json, json.dumps(payload, indent=2) + "\n", force=True)
    atomic_write_text(folder.results_csv, results.table.to_csv(index=False), force=True)
    atomic_write_text(
        folder.per_recording_csv, results.per_recording.to_csv(index=False), force=True
    )
    sources = " + ".join(c["name"] for c in [cfg["source"], *cfg.get("extra_sources", [])])
    title = (
        f"# {sources} → {cfg['target']['name']}, aligner {cfg['aligner']['name']}"
        f", encoder {cfg['encoder']['name']}, seed {cfg['seed']}\n\n"
        "RMSE and MAE on the target's test recordings, averaged over recordings "
        "(m/s for vx, vy; rad/s for wz).\n\n"
    )
    atomic_write_text(folder.results_md, title + _yardstick_markdown(results), force=True)
    buf = io.BytesIO()
    torch.save(results.weights, buf)
    atomic_write_bytes(folder.weights, buf.getvalue(), force=True)
    _write_arrays(results, folder)
    _write_tracks(results, folder.tracks)
    written = sorted({*folder.RESULT_FILES, folder.TRACKS} - {folder.MANIFEST})
    hashes = {f: sha256_file(out / f) for f in written}
    man = manifest(
        cfg,
        seed=results.config.seed,
        extra={"wall_time_s": wall_time, "sha256": hashes, "estimators": results.sizes},
    )
    atomic_write_text(folder.manifest, json.dumps(man, indent=2) + "\n", force=True)
    if render:
        render_report(out)
    remove_checkpoints(folder.checkpoints)
    write_marker(out, unhashed=folder.RENDERED)
    return out
