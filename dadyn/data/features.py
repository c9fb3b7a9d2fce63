"""Model features and actions from canonical recordings.

Features (per sample): ``pressure, roll, pitch, gyro_x..z, acc_x..z``, then per fin
``fin{i}_amp, sin(fin{i}_offset), cos(fin{i}_offset)``, then the frequency column(s).

Two choices, and why:

- **Yaw is left out.** The dynamics are invariant to heading: a body-frame velocity does not
  depend on where the robot points in the pool, so absolute yaw carries no signal for the label,
  while its drift (Micro-CAT has no magnetometer) would hand the models a spurious robot cue.
  Yaw *rate* still enters through ``gyro_z``.
- **Offsets enter as sin and cos.** A lateral fin's offset sweeps [−π, π], and −π and π are the
  same command; sin/cos make the feature continuous across that seam.

The action ``a_t`` is the fin part of the features (amplitudes, offset sin/cos, frequency).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from dadyn.data.schema import FIN_FREQ_COLUMN, LABEL_COLUMNS, SENSOR_COLUMNS, count_fins

SENSOR_FEATURES: tuple[str, ...] = tuple(c for c in SENSOR_COLUMNS if c not in ("time", "yaw"))
"""The sensor columns that are features: all but the time stamp and (see above) the yaw."""


def feature_names(n_fins: int, *, per_fin_freq: bool = False) -> list[str]:
    """Names of the feature columns, in order."""
    names = list(SENSOR_FEATURES)
    for i in range(1, n_fins + 1):
        names += [f"fin{i}_amp", f"sin(fin{i}_offset)", f"cos(fin{i}_offset)"]
    if per_fin_freq:
        names += [f"fin{i}_freq" for i in range(1, n_fins + 1)]
    else:
        names.append(FIN_FREQ_COLUMN)
    return names


def action_slice(n_fins: int) -> slice:
    """Where the action (fin commands) sits among the features."""
    return slice(len(SENSOR_FEATURES), None)


def features(table: pd.DataFrame) -> np.ndarray:
    """The (N × F) float64 feature matrix of one canonical table (float32 after scaling)."""
    n = count_fins(table.columns)
    cols: list[np.ndarray] = [table[c].to_numpy(np.float64) for c in SENSOR_FEATURES]
    for i in range(1, n + 1):
        off = table[f"fin{i}_offset"].to_numpy(np.float64)
        cols += [table[f"fin{i}_amp"].to_numpy(np.float64), np.sin(off), np.cos(off)]
    if FIN_FREQ_COLUMN in table.columns:
        cols.append(table[FIN_FREQ_COLUMN].to_numpy(np.float64))
    else:
        cols += [table[f"fin{i}_freq"].to_numpy(np.float64) for i in range(1, n + 1)]
    return np.stack(cols, axis=1)


def labels(table: pd.DataFrame, columns: tuple[str, ...] = LABEL_COLUMNS) -> np.ndarray:
    """The (N × 3) float32 labels ``vx, vy, wz`` (or another yardstick's ``columns``); NaN
    where unknown or absent."""
    out = np.full((len(table), len(columns)), np.nan, dtype=np.float32)
    for j, c in enumerate(columns):
        if c in table.columns:
            out[:, j] = table[c].to_numpy(np.float32)
    return out
