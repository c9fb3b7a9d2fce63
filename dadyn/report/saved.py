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

REQUIRED_FILES: tuple[str, ...] = (
    "results.json",
    "results.csv",
    "predictions.npz",
    "embeddings.npz",
    "manifest.json",
)
"""The files of a run folder that a report is rendered from (``weights.pt`` is not needed)."""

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
    """

    path: Path
    table: pd.DataFrame
    per_recording: pd.DataFrame
    histories: dict[str, dict[str, list[float]]]
    predictions: dict[str, dict[str, np.ndarray]]
    embeddings: dict[str, np.ndarray]
    manifest: dict[str, Any]
    results: dict[str, Any] = field(default_factory=dict)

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
        """Ground-truth (vx, vy, wz) of the target predictions on ``recording``, if saved."""
        return self.embeddings.get(f"labels/{recording}")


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
    missing = [f for f in REQUIRED_FILES if not (path / f).is_file()]
    if missing:
        raise RunFolderError(f"{path} is an incomplete run folder: {_names(missing)}")


def _check_lengths(
    path: Path, predictions: dict[str, dict[str, np.ndarray]], embeddings: dict[str, np.ndarray]
) -> None:
    for model, recs in predictions.items():
        for rid, arr in recs.items():
            if arr.ndim != 2 or arr.shape[1] != 3:
                raise RunFolderError(
                    f"{path / 'predictions.npz'} cannot be read: {model}/{rid} has shape "
                    f"{arr.shape}, expected (N, 3)"
                )
            for key in (f"time/{rid}", f"labels/{rid}"):
                if key in embeddings and len(embeddings[key]) != len(arr):
                    raise RunFolderError(
                        f"{path / 'embeddings.npz'} cannot be read: {key} has "
                        f"{len(embeddings[key])} rows, the predictions of {model} {len(arr)}"
                    )


def load_run(path: Path | str) -> SavedRun:
    """Read a run folder written by :func:`dadyn.report.run_folder.write_run`.

    Raises
    ------
    RunFolderError
        A required file is missing or unreadable, or ``embeddings.npz`` lacks the test
        windows of either robot.
    """
    path = Path(path)
    check_run_folder(path)
    results = _read_json(path / "results.json")
    manifest = _read_json(path / "manifest.json")
    table = _read_csv(path / "results.csv")
    if "model" not in table.columns:
        raise RunFolderError(f"{path / 'results.csv'} cannot be read: it has no model column")
    predictions: dict[str, dict[str, np.ndarray]] = {}
    for key, arr in _read_npz(path / "predictions.npz").items():
        model, _, rid = key.partition("/")
        predictions.setdefault(model, {})[rid] = arr
    embeddings = _read_npz(path / "embeddings.npz")
    lacking = [k for k in EMBEDDING_KEYS if k not in embeddings]
    if lacking:
        raise RunFolderError(
            f"{path / 'embeddings.npz'} cannot be read: it has no {', '.join(lacking)}"
        )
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
    )
