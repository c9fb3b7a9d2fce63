"""How well a label-free score ranks models: Spearman's ρ against the true target error over
a grid, and the model each score would pick next to the truly best one."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats

RANK_COLUMNS = [
    "score",
    "n",
    "spearman_rho",
    "p_value",
    "picked",
    "picked_error",
    "best",
    "best_error",
    "regret",
]
"""One row per score: ρ and its two-sided p over the ``n`` rows where both are finite, the
row the score picks (its lowest), that row's true error, the truly best row and its error,
and the regret (picked − best error)."""


def spearman(score: np.ndarray, truth: np.ndarray) -> tuple[float, float, int]:
    """Spearman's ρ (:func:`scipy.stats.spearmanr`), its p and the number of rows, over the
    rows where both are finite; NaN with fewer than 3 rows or a constant column."""
    s, t = np.asarray(score, dtype=np.float64), np.asarray(truth, dtype=np.float64)
    keep = np.isfinite(s) & np.isfinite(t)
    s, t = s[keep], t[keep]
    n = int(keep.sum())
    if n < 3 or np.ptp(s) == 0 or np.ptp(t) == 0:
        return math.nan, math.nan, n
    res = stats.spearmanr(s, t)
    return float(res.statistic), float(res.pvalue), n


def rank_scores(table: pd.DataFrame, scores: Sequence[str], truth: str, label: str) -> pd.DataFrame:
    """:data:`RANK_COLUMNS` for each of ``scores`` (columns of ``table``, lower is better)
    against the column ``truth``; rows are named by the column ``label``. A tie picks the
    first row."""
    rows = []
    finite = table[np.isfinite(table[truth].to_numpy(dtype=np.float64))]
    best = finite.loc[finite[truth].idxmin()] if len(finite) else None
    for name in scores:
        rho, p, n = spearman(table[name].to_numpy(), table[truth].to_numpy())
        valid = finite[np.isfinite(finite[name].to_numpy(dtype=np.float64))]
        pick = valid.loc[valid[name].idxmin()] if len(valid) else None
        rows.append(
            {
                "score": name,
                "n": n,
                "spearman_rho": rho,
                "p_value": p,
                "picked": None if pick is None else pick[label],
                "picked_error": math.nan if pick is None else float(pick[truth]),
                "best": None if best is None else best[label],
                "best_error": math.nan if best is None else float(best[truth]),
                "regret": math.nan
                if pick is None or best is None
                else float(pick[truth]) - float(best[truth]),
            }
        )
    return pd.DataFrame(rows, columns=RANK_COLUMNS)
