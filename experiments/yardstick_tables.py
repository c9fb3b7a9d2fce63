"""The tables of docs/method.md's "Against the truth": every row of one or more comparisons,
RMSE mean ± std over seeds against each yardstick, and the label-noise floor of their cells.

Reads finished ``dadyn compare`` folders (``compare.csv`` and each cell's ``results.json``);
runs nothing::

    python experiments/yardstick_tables.py runs/yardsticks-zscore runs/yardsticks-similarity

Each folder gives one table per yardstick the cells scored (labels, clean labels, truth) with
the rows in the cells' order, then the noise floor: the labels' RMSE against the clean labels
and against the truth on the target's and the source's test recordings, mean over the cells.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from dadyn.evaluate import COMPONENTS, metric_name, yardsticks_of

NAMES = {"labels": "labels", "clean": "clean labels", "truth": "truth"}


def _cell(mean: float, std: float) -> str:
    if math.isnan(mean):
        return "–"
    return f"{mean:.4f}" if math.isnan(std) else f"{mean:.4f} ± {std:.4f}"


def yardstick_table(table: pd.DataFrame, yardstick: str) -> list[str]:
    """RMSE of vx, vy, wz against ``yardstick``, mean ± std over seeds, one line per row."""
    lines = [
        f"Against the {NAMES[yardstick]} (RMSE, mean ± std over seeds):",
        "",
        "| model | vx [m/s] | vy [m/s] | wz [rad/s] |",
        "|---|---:|---:|---:|",
    ]
    for _, r in table.iterrows():
        cols = [metric_name("rmse", c, yardstick) for c in COMPONENTS]
        cells = [_cell(r[f"{c}_mean"], r[f"{c}_std"]) for c in cols]
        lines.append(f"| {r['model']} | " + " | ".join(cells) + " |")
    return lines


def noise_floor(folder: Path) -> list[str]:
    """The labels' RMSE against each other yardstick, per robot, mean over the cells."""
    floors: dict[tuple[str, str], list[list[float]]] = {}
    for path in sorted((folder / "cells").glob("*/results.json")):
        payload = json.loads(path.read_text())
        for role, by_yardstick in (payload.get("label_noise_floor") or {}).items():
            for y, m in by_yardstick.items():
                floors.setdefault((role, y), []).append([m[f"rmse_{c}"] for c in COMPONENTS])
    lines = [
        "Label-noise floor (the labels' RMSE against each yardstick, mean over the cells):",
        "",
        "| robot | labels against | vx [m/s] | vy [m/s] | wz [rad/s] |",
        "|---|---|---:|---:|---:|",
    ]
    for (role, y), values in sorted(floors.items(), key=lambda kv: (kv[0][0] != "target", kv[0])):
        mean = np.mean(values, axis=0)
        lines.append(f"| {role} | {NAMES[y]} | " + " | ".join(f"{v:.4f}" for v in mean) + " |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="finished dadyn compare folders")
    args = parser.parse_args()
    for folder in args.folders:
        table = pd.read_csv(folder / "compare.csv")
        seeds = int(table["n_seeds"].max())
        print(f"## {folder} ({seeds} seeds)\n")
        for y in yardsticks_of(table, "_mean"):
            print("\n".join(yardstick_table(table, y)) + "\n")
        print("\n".join(noise_floor(folder)) + "\n")


if __name__ == "__main__":
    main()
