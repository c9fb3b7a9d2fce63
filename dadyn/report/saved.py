"""A run folder read back from disk: what the plots and the report are drawn from.

Nothing here retrains or re-simulates: a report is a function of the saved files alone.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from dadyn.evaluate import METRIC_COLUMNS, present_metric_columns
from dadyn.run_folder import RunFolder

TRACKS_FILE = RunFolder.TRACKS
"""Per target test recording with camera poses, what dead reckoning needs: ``<column>/<recording>``
for the columns :data:`TRACK_COLUMNS` (and the simulator's ``true_vx``, ``true_vy``,
``true_wz`` where recorded), one value a sample. Optional: older run folders lack it and their
reports draw no trajectory."""

STD_PREFIX = "std/"
"""Keys of ``predictions.npz`` that hold a row's predictive std, not its predictions."""

TRACK_COLUMNS: tuple[str, ...] = ("time", "yaw", "pose_x", "pose_y", "pose_yaw")
"""What each recording of :data:`TRACKS_FILE` must hold."""

EMBEDDING_KEYS: tuple[str, ...] = ("inputs_source", "inputs_target")
"""What ``embeddings.npz`` must hold; ``latents_*`` are there when the run trained the
autoencoder."""


class RunFolderError(FileNotFoundError):
    """A run folder is missing, incomplete or holds a file that cannot be read."""


@dataclass
class SavedRun:
    """The saved outputs of one run.

    Attributes
    ----------
    path
        The run folder.
    table
        One row per model: RMSE and MAE per component, averaged over target test recordings.
    per_recording
        The same metrics per target test recording (empty when not saved).
    histories
        Model → loss term → per-epoch values.
    predictions
        Model → recording → predicted (vx, vy, wz), one row per labelled test window.
    embeddings
        Test windows and latents of both robots (``inputs_*``, ``latents_*``, ``labels_*``),
        and per recording the time stamps (``time/<recording>``) and, when saved, the
        ground truth (``labels/<recording>``) of the target predictions.
    manifest
        Resolved config, seed, versions, git revision.
    results
        The rest of ``results.json`` (row diagnostics, dataset summary, wall time).
    tracks
        Recording → its samples' ``time``, ``yaw``, ``pose_*`` (and ``true_*``), from
        :data:`TRACKS_FILE`; empty for a folder without it.
    """

    path: Path
    table: pd.DataFrame
    per_recording: pd.DataFrame
    histories: dict[str, dict[str, list[float]]]
    predictions: dict[str, dict[str, np.ndarray]]
    embeddings: dict[str, np.ndarray]
    manifest: dict[str, Any]
    results: dict[str, Any] = field(default_factory=dict)
    tracks: dict[str, pd.DataFrame] = field(default_factory=dict)
    stds: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    """Model → recording → predictive ``std_vx, std_vy, std_wz`` (``std/<model>/<rid>`` in
    ``predictions.npz``), for the rows that give a variance."""

    @property
    def config(self) -> dict[str, Any]:
        """The resolved experiment config of the run."""
        return dict(self.manifest.get("config", {}))

    @property
    def diagnostics(self) -> dict[str, dict[str, float]]:
        """Row → its fit's diagnostics (e.g. ``{"alpha": 0.1}`` for a linear probe); read
        from ``probe_alphas`` in run folders written before rows reported diagnostics."""
        saved = self.results.get("diagnostics")
        if isinstance(saved, dict):
            return {str(m): dict(stats) for m, stats in saved.items()}
        alphas = self.results.get("probe_alphas") or {}
        return {str(m): {"alpha": a} for m, a in alphas.items()}

    @property
    def recordings(self) -> list[str]:
        """Target test recordings with predictions, in the order they were saved."""
        seen: dict[str, None] = {}
        for recs in self.predictions.values():
            seen.update(dict.fromkeys(recs))
        return list(seen)

    def time(self, recording: str) -> np.ndarray | None:
        """Time stamps [s] of the target predictions on ``recording``, if saved."""
        return self.embeddings.get(f"time/{recording}")

    def truth(self, recording: str) -> np.ndarray | None:
        """The labels (vx, vy, wz) of the target predictions on ``recording``, if saved."""
        return self.embeddings.get(f"labels/{recording}")

    def true_velocity(self, recording: str) -> np.ndarray | None:
        """The true (vx, vy, wz) at the target predictions' windows on ``recording``, where
        its test recording had ``true_*`` columns."""
        return self.embeddings.get(f"true/{recording}")


def _names(files: list[str]) -> str:
    if len(files) == 1:
        return f"{files[0]} is missing"
    return ", ".join(files[:-1]) + f" and {files[-1]} are missing"


def _unreadable(path: Path, exc: Exception) -> RunFolderError:
    return RunFolderError(f"{path} cannot be read: {exc}")


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise _unreadable(path, exc) from exc
    if not isinstance(data, dict):
        raise RunFolderError(f"{path} cannot be read: expected a JSON object")
    return data


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as npz:
            return {k: npz[k] for k in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        raise _unreadable(path, exc) from exc


def _read_csv(path: Path) -> pd.DataFrame:
    try:
        return pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise _unreadable(path, exc) from exc


_REWRITE = "write the run folder again with dadyn run --force"


def _tampered(path: Path, problem: str) -> RunFolderError:
    return RunFolderError(f"{path} cannot be read: {problem}; {_REWRITE}")


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _check_results(path: Path, results: dict[str, Any]) -> None:
    """Refuse a ``results.json`` whose histories, per-recording rows or diagnostics do not
    have the shapes :func:`~dadyn.report.run_folder.write_run` writes, naming the key."""
    for key in ("histories", "per_recording"):
        if key not in results:
            raise _tampered(path, f"it has no key {key!r}")
    histories = results["histories"]
    if not isinstance(histories, dict) or not all(isinstance(t, dict) for t in histories.values()):
        raise _tampered(path, "'histories' must map each model to its loss terms")
    for model, terms in histories.items():
        for term, values in terms.items():
            if not isinstance(values, list) or not all(map(_is_number, values)):
                raise _tampered(path, f"'histories.{model}.{term}' must be a list of numbers")
    rows = results["per_recording"]
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise _tampered(path, "'per_recording' must be a list of rows")
    for i, row in enumerate(rows):
        lacking = [k for k in ("model", "recording") if k not in row]
        if lacking:
            raise _tampered(path, f"'per_recording[{i}]' has no key {lacking[0]!r}")
    diagnostics = results.get("diagnostics", {})
    if not isinstance(diagnostics, dict):
        raise _tampered(path, "'diagnostics' must map each model to its figures")
    for model, stats in diagnostics.items():
        if not isinstance(stats, dict) or not all(map(_is_number, stats.values())):
            raise _tampered(path, f"'diagnostics.{model}' must map names to numbers")


def _check_table(path: Path, table: pd.DataFrame) -> None:
    """Refuse a ``results.csv`` without the model and metric columns, or with a metric that
    is not a number, naming the column and row."""
    for column in ("model", *METRIC_COLUMNS):
        if column not in table.columns:
            raise _tampered(path, f"it has no column {column!r}")
    for column in present_metric_columns(table):
        numbers = pd.to_numeric(table[column], errors="coerce")
        bad = numbers.isna() & table[column].notna()
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            value = table[column].iloc[row]
            raise _tampered(path, f"column {column!r}, row {row}: {value!r} is not a number")


def check_run_folder(path: Path) -> None:
    """Raise :class:`RunFolderError` unless ``path`` holds every file a report needs.

    Raises
    ------
    RunFolderError
        ``"<path>: no such run folder"``, or ``"<path> is an incomplete run folder:
        predictions.npz is missing"`` (every missing file named).
    """
    if not path.is_dir():
        raise RunFolderError(f"{path}: no such run folder")
    missing = RunFolder(path).missing(RunFolder.REQUIRED_FILES)
    if missing:
        raise RunFolderError(f"{path} is an incomplete run folder: {_names(missing)}")


def _check_lengths(
    path: Path, predictions: dict[str, dict[str, np.ndarray]], embeddings: dict[str, np.ndarray]
) -> None:
    for model, recs in predictions.items():
        for rid, arr in recs.items():
            if arr.ndim != 2 or arr.shape[1] != 3:
                raise RunFolderError(
                    f"{RunFolder(path).predictions} cannot be read: {model}/{rid} has shape "
                    f"{arr.shape}, expected (N, 3)"
                )
            for key in (f"time/{rid}", f"labels/{rid}"):
                if key in embeddings and len(embeddings[key]) != len(arr):
                    raise RunFolderError(
                        f"{RunFolder(path).embeddings} cannot be read: {key} has "
                        f"{len(embeddings[key])} rows, the predictions of {model} {len(arr)}"
                    )


def _read_tracks(path: Path) -> dict[str, pd.DataFrame]:
    """The recordings of ``tracks.npz`` as tables (none when the file is absent), refusing
    one without a column of :data:`TRACK_COLUMNS` or with columns of different lengths."""
    if not path.is_file():
        return {}
    columns: dict[str, dict[str, np.ndarray]] = {}
    for key, arr in _read_npz(path).items():
        column, _, rid = key.partition("/")
        columns.setdefault(rid, {})[column] = arr
    out = {}
    for rid, cols in columns.items():
        lacking = [c for c in TRACK_COLUMNS if c not in cols]
        if lacking:
            raise _tampered(path, f"recording {rid!r} has no {lacking[0]!r}")
        lengths = {len(a) for a in cols.values()}
        if len(lengths) != 1 or any(a.ndim != 1 for a in cols.values()):
            raise _tampered(path, f"the columns of recording {rid!r} differ in shape")
        out[rid] = pd.DataFrame({c: cols[c] for c in sorted(cols, key=_column_order)})
    return out


def _column_order(column: str) -> tuple[int, str]:
    return (TRACK_COLUMNS.index(column) if column in TRACK_COLUMNS else len(TRACK_COLUMNS), column)


def load_run(path: Path | str) -> SavedRun:
    """Read a run folder written by :func:`dadyn.report.run_folder.write_run`.

    Raises
    ------
    RunFolderError
        A required file is missing or unreadable, ``results.json`` or ``results.csv`` lacks a
        key or column or holds a value of the wrong kind (the file and key named), or
        ``embeddings.npz`` lacks the test windows of either robot.
    """
    path = Path(path)
    check_run_folder(path)
    folder = RunFolder(path)
    results = _read_json(folder.results_json)
    manifest = _read_json(folder.manifest)
    _check_results(folder.results_json, results)
    table = _read_csv(folder.results_csv)
    _check_table(folder.results_csv, table)
    predictions: dict[str, dict[str, np.ndarray]] = {}
    stds: dict[str, dict[str, np.ndarray]] = {}
    for key, arr in _read_npz(folder.predictions).items():
        into = stds if key.startswith(STD_PREFIX) else predictions
        model, _, rid = key.removeprefix(STD_PREFIX).partition("/")
        into.setdefault(model, {})[rid] = arr
    embeddings = _read_npz(folder.embeddings)
    lacking = [k for k in EMBEDDING_KEYS if k not in embeddings]
    if lacking:
        raise RunFolderError(f"{folder.embeddings} cannot be read: it has no {', '.join(lacking)}")
    _check_lengths(path, predictions, embeddings)
    histories = {
        str(m): {str(k): [float(x) for x in v] for k, v in terms.items()}
        for m, terms in results.pop("histories", {}).items()
    }
    per_recording = pd.DataFrame(results.pop("per_recording", []))
    results.pop("models", None)
    return SavedRun(
        path=path,
        table=table,
        per_recording=per_recording,
        histories=histories,
        predictions=predictions,
        embeddings=embeddings,
        manifest=manifest,
        results=results,
        tracks=_read_tracks(folder.tracks),
        stds=stds,
    )
