"""Result tables as markdown and as rich tables, against one yardstick each."""

from __future__ import annotations

import math

import pandas as pd
from rich.table import Table

from dadyn.evaluate import COMPONENTS, METRIC_COLUMNS, YARDSTICKS, metric_columns

YARDSTICK_NAMES = {"labels": "labels", "clean": "clean labels", "truth": "truth"}
"""How a yardstick is named in titles and captions."""

HEADERS = {
    f"{m}_{prefix}{c}": f"{m.upper()} {c}" + ("" if y == "labels" else f" ({y})")
    for y, prefix in zip(YARDSTICKS, ("", "clean_", "true_"), strict=True)
    for c in COMPONENTS
    for m in ("rmse", "mae")
}
"""Column → its header: ``RMSE vx`` against the labels, ``RMSE vx (truth)`` otherwise."""


def cell(value: object, digits: int = 4) -> str:
    """A metric as text; NaN (a component a row does not estimate) as an en dash."""
    if isinstance(value, float) and math.isnan(value):
        return "–"
    return f"{value:.{digits}f}" if isinstance(value, float | int) else str(value)


def markdown_table(table: pd.DataFrame, *, digits: int = 4, yardstick: str = "labels") -> str:
    """The Table-I layout: one row per model, RMSE and MAE per component against
    ``yardstick``."""
    cols = metric_columns(yardstick)
    head = "| Model | " + " | ".join(HEADERS[METRIC_COLUMNS[i]] for i in range(len(cols))) + " |"
    rule = "|---|" + "---:|" * len(cols)
    rows = [
        f"| {r['model']} | " + " | ".join(cell(r[c], digits) for c in cols) + " |"
        for _, r in table.iterrows()
    ]
    return "\n".join([head, rule, *rows]) + "\n"


def rich_table(
    table: pd.DataFrame, *, title: str, digits: int = 4, yardstick: str = "labels"
) -> Table:
    """The same table for the terminal, its title naming the yardstick."""
    cols = metric_columns(yardstick)
    out = Table(title=f"{title}, against the {YARDSTICK_NAMES[yardstick]}")
    out.add_column("model")
    for i in range(len(cols)):
        out.add_column(HEADERS[METRIC_COLUMNS[i]], justify="right")
    for _, r in table.iterrows():
        out.add_row(str(r["model"]), *(cell(r[c], digits) for c in cols))
    return out
