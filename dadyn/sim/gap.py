"""The domain gap between two robots' recordings, feature by feature.

For every canonical input feature (pressure, attitude, gyro, acceleration, fin commands and
frequency) the two-sample Kolmogorov–Smirnov statistic D (scipy.stats.ks_2samp) compares the
pooled samples of the two recording sets: D = 0 for identical distributions, 1 for disjoint ones.
Samples within a recording are strongly autocorrelated, so the p-values overstate significance;
D itself is the figure to read.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy.stats import ks_2samp

from dadyn.data.recording import Recording
from dadyn.data.schema import SENSOR_COLUMNS, fin_columns

DEFAULT_MAX_SAMPLES = 20_000
"""Samples per side (evenly thinned) used for the test."""


def feature_columns(recordings: Sequence[Recording]) -> list[str]:
    """The canonical input features the recordings share (sensors but time, fins, frequency)."""
    first = recordings[0].table.columns
    n_fins = sum(1 for c in first if c.endswith("_amp") and c.startswith("fin"))
    candidates = [c for c in SENSOR_COLUMNS if c != "time"] + fin_columns(max(n_fins, 1))
    return [c for c in candidates if all(c in r.table.columns for r in recordings)]


def _pooled(recordings: Sequence[Recording], column: str, max_samples: int) -> np.ndarray:
    x = np.concatenate([r.table[column].to_numpy(dtype=float) for r in recordings])
    x = x[np.isfinite(x)]
    if x.size > max_samples:
        x = x[np.linspace(0, x.size - 1, max_samples).astype(int)]
    return x


def feature_gap(
    a: Sequence[Recording],
    b: Sequence[Recording],
    columns: Sequence[str] | None = None,
    *,
    max_samples: int = DEFAULT_MAX_SAMPLES,
) -> pd.DataFrame:
    """Two-sample KS statistic per feature between recording sets ``a`` and ``b``.

    Parameters
    ----------
    a, b
        Recordings of the two robots (at least one each).
    columns
        Features to compare (default: :func:`feature_columns` of both sets).
    max_samples
        Largest number of samples per side (evenly thinned).

    Returns
    -------
    pandas.DataFrame
        One row per feature: ``feature``, ``ks`` (D), ``p_value``, and the median and
        interquartile range of each side.
    """
    if not a or not b:
        raise ValueError("feature_gap needs at least one recording on each side")
    cols = list(columns) if columns is not None else feature_columns([*a, *b])
    rows = []
    for c in cols:
        xa, xb = _pooled(a, c, max_samples), _pooled(b, c, max_samples)
        res = ks_2samp(xa, xb)
        qa, qb = np.quantile(xa, [0.25, 0.5, 0.75]), np.quantile(xb, [0.25, 0.5, 0.75])
        rows.append(
            {
                "feature": c,
                "ks": float(res.statistic),
                "p_value": float(res.pvalue),
                "median_a": float(qa[1]),
                "iqr_a": float(qa[2] - qa[0]),
                "median_b": float(qb[1]),
                "iqr_b": float(qb[2] - qb[0]),
            }
        )
    return pd.DataFrame(rows)
