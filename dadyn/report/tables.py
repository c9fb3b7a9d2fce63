"""Result tables as markdown and as rich tables."""

from __future__ import annotations

import pandas as pd
from rich.table import Table

from dadyn.evaluate import METRIC_COLUMNS

HEADERS = {
    "rmse_vx": "RMSE vx",
    "mae_vx": "MAE vx",
    "rmse_vy": "RMSE vy",
    "mae_vy": "MAE vy",
    "rmse_wz": "RMSE wz",
    "mae_wz": "MAE wz",
}


def markdown_table(table: pd.DataFrame, *, digits: int = 4) -> str:
    """The Table-I layout: one row per model, RMSE and MAE per component."""
    head = "| Model | " + " | ".join(HEADERS[c] for c in METRIC_COLUMNS) + " |"
    rule = "|---|" + "---:|" * len(METRIC_COLUMNS)
    rows = [
        f"| {r['model']} | " + " | ".join(f"{r[c]:.{digits}f}" for c in METRIC_COLUMNS) + " |"
        for _, r in table.iterrows()
    ]
    return "\n".join([head, rule, *rows]) + "\n"


def rich_table(table: pd.DataFrame, *, title: str, digits: int = 4) -> Table:
    """The same table for the terminal."""
    out = Table(title=title)
    out.add_column("model")
    for c in METRIC_COLUMNS:
        out.add_column(HEADERS[c], justify="right")
    for _, r in table.iterrows():
        out.add_row(str(r["model"]), *(f"{r[c]:.{digits}f}" for c in METRIC_COLUMNS))
    return out
