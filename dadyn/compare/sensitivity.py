"""How each swept config key moves the errors: per key, every model's RMSE at each of the key's
values, mean and 95 % t-interval over seeds, per aligner × encoder × values of the other keys.

Ablation cells are left out: their variants set a key of their own.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from dadyn.compare.analyse import cell_results
from dadyn.compare.plan import FULL, Cell, variant_name
from dadyn.evaluate import COMPONENTS, metric_name

SENSITIVITY_METRICS = ("rmse_vx", "rmse_vy", "rmse_wz")
"""The metrics against the labels; :func:`sensitivity_metrics` gives another yardstick's."""
SENSITIVITY_COLUMNS = [
    "key",
    "value",
    "aligner",
    "encoder",
    "others",
    "model",
    "metric",
    "n_seeds",
    "mean",
    "std",
    "ci95_low",
    "ci95_high",
]
"""One row per swept key × its value × aligner × encoder × the other keys' values
(``others``, as ``key=value`` pairs; empty for one key) × model × metric."""
CI_LEVEL = 0.95


def swept_keys(cells: Sequence[Cell]) -> list[str]:
    """The keys, in grid order, that take at least two values over the non-ablated cells."""
    values: dict[str, set[str]] = {}
    for cell in cells:
        if not cell.ablated:
            for key, text in cell.point:
                values.setdefault(key, set()).add(text)
    return [key for key, seen in values.items() if len(seen) > 1]


def t_interval(values: np.ndarray) -> tuple[float, float, float, float]:
    """Mean, sample std (ddof = 1) and the two-sided 95 % Student-t interval of the mean;
    NaN spread and interval for one value."""
    v = np.asarray(values, dtype=np.float64)
    mean = float(v.mean())
    if len(v) < 2:
        return mean, float("nan"), float("nan"), float("nan")
    std = float(v.std(ddof=1))
    half = float(stats.t.ppf(0.5 + CI_LEVEL / 2, len(v) - 1)) * std / np.sqrt(len(v))
    return mean, std, mean - half, mean + half


def sensitivity_metrics(yardstick: str = "labels") -> tuple[str, ...]:
    """The RMSE columns of each component against ``yardstick``."""
    return tuple(metric_name("rmse", c, yardstick) for c in COMPONENTS)


def _key_rows(
    long: pd.DataFrame, key: str, points: dict[str, dict[str, str]], metrics: Sequence[str]
) -> list[dict]:
    long = long.assign(
        value=[points[v][key] for v in long["variant"]],
        others=[variant_name(None, [(k, t) for k, t in points[v].items() if k != key])
                for v in long["variant"]],
    )  # fmt: skip
    long["others"] = long["others"].replace(FULL, "")
    rows = []
    groups = ["aligner", "encoder", "others", "model", "value"]
    for (a, e, others, model, value), g in long.groupby(groups, sort=False):
        for metric in metrics:
            mean, std, low, high = t_interval(g[metric].to_numpy())
            rows.append(
                {"key": key, "value": value, "aligner": a, "encoder": e, "others": others,
                 "model": model, "metric": metric, "n_seeds": len(g), "mean": mean,
                 "std": std, "ci95_low": low, "ci95_high": high}
            )  # fmt: skip
    return rows


def sensitivity_table(out: Path, cells: Sequence[Cell], yardstick: str = "labels") -> pd.DataFrame:
    """:data:`SENSITIVITY_COLUMNS` for every :func:`swept_keys` key over the finished
    non-ablated ``cells``, RMSE against ``yardstick``, in grid, value and the runs' own row
    order."""
    full = [c for c in cells if not c.ablated]
    keys = swept_keys(full)
    if not keys:
        return pd.DataFrame(columns=SENSITIVITY_COLUMNS)
    long = cell_results(out, full)
    points = {c.variant: dict(c.point) for c in full}
    order = {m: i for i, m in enumerate(dict.fromkeys(long["model"]))}
    metrics = sensitivity_metrics(yardstick)
    rows = []
    for key in keys:
        part = pd.DataFrame(_key_rows(long, key, points, metrics), columns=SENSITIVITY_COLUMNS)
        values = list(dict.fromkeys(t for c in full for k, t in c.point if k == key))
        part["_v"] = part["value"].map({v: i for i, v in enumerate(values)})
        part["_m"] = part["model"].map(lambda m: order.get(m, len(order)))
        combos = list(map(tuple, part[["aligner", "encoder", "others"]].to_numpy()))
        first = {c: i for i, c in reversed(list(enumerate(combos)))}
        part["_c"] = [first[c] for c in combos]
        rows.append(part.sort_values(["_m", "_c", "_v"], kind="stable"))
    table = pd.concat(rows, ignore_index=True)
    return table[SENSITIVITY_COLUMNS]
