"""Metrics: RMSE and MAE of vx, vy and wz per target test recording, and their average."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd
from sklearn.metrics import mean_absolute_error, root_mean_squared_error

from dadyn.data.windows import WindowSet

COMPONENTS: tuple[str, ...] = ("vx", "vy", "wz")
METRIC_COLUMNS: list[str] = [f"{m}_{c}" for c in COMPONENTS for m in ("rmse", "mae")]


def component_metrics(y_true: np.ndarray, y_pred: np.ndarray) -> dict[str, float]:
    """RMSE and MAE of each component over the rows where the label is known."""
    if y_true.shape != y_pred.shape or y_true.ndim != 2 or y_true.shape[1] != len(COMPONENTS):
        raise ValueError(f"expected two (N, 3) arrays, got {y_true.shape} and {y_pred.shape}")
    out: dict[str, float] = {}
    for j, c in enumerate(COMPONENTS):
        ok = np.isfinite(y_true[:, j])
        if not ok.any():
            raise ValueError(f"no known {c} label to score against")
        out[f"rmse_{c}"] = float(root_mean_squared_error(y_true[ok, j], y_pred[ok, j]))
        out[f"mae_{c}"] = float(mean_absolute_error(y_true[ok, j], y_pred[ok, j]))
    return {k: out[k] for k in METRIC_COLUMNS}


def evaluate_recordings(
    model: str, predict: Callable[[WindowSet], np.ndarray], test: WindowSet
) -> pd.DataFrame:
    """One row of metrics per test recording for ``model`` (labelled windows only)."""
    rows = []
    for rid, windows in test.labelled().by_recording().items():
        y = windows.y().numpy()
        rows.append({"model": model, "recording": rid, **component_metrics(y, predict(windows))})
    if not rows:
        raise ValueError(f"{model}: the test recordings hold no labelled window")
    return pd.DataFrame(rows)


def average_over_recordings(per_recording: pd.DataFrame) -> pd.DataFrame:
    """The mean of each metric over recordings, per model, in first-seen model order."""
    order = list(dict.fromkeys(per_recording["model"]))
    mean = per_recording.groupby("model", sort=False)[METRIC_COLUMNS].mean()
    return mean.loc[order].reset_index()
