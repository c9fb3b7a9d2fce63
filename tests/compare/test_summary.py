"""compare.csv from the cells' own tables, without training a cell: the mean and sample std
over seeds of every row a cell has, in the cells' order, the few-shot rows of ``--rows all``
kept (the end-to-end table of a real comparison: ``test_analyse.py``, slow)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dadyn.compare import plan, summary_table
from dadyn.compare.analyse import DIVERGENCE_COLUMNS
from dadyn.compare.outputs import write_outputs
from dadyn.compare.plan import Cell, cell_dir
from dadyn.evaluate import METRIC_COLUMNS
from dadyn.registry import registry
from tests.compare.toy import toy_grid

ALL_ROWS = [spec.name for spec in registry("rows").create("all").specs()]
FEW_SHOT_ROWS = [spec.name for spec in registry("rows").create("few-shot").specs()]
DROPPED = ("none-cnn-seed1", "ridge")
"""A row one cell lacks: its mean is the other seed's alone, its std NaN."""


def _write_cells(out: Path, cells: list[Cell]) -> dict[tuple[str, int, str], np.ndarray]:
    """A ``results.csv`` of seeded numbers in each cell's folder; the numbers by (aligner,
    seed, model). The gyro row scores ``wz`` only, as the real one does."""
    rng = np.random.default_rng(7)
    numbers = {}
    for cell in cells:
        rows = [m for m in ALL_ROWS if (cell.key, m) != DROPPED]
        values = rng.uniform(0.01, 0.5, size=(len(rows), len(METRIC_COLUMNS)))
        values[rows.index("gyro"), :4] = np.nan
        folder = cell_dir(out, cell)
        folder.mkdir(parents=True)
        frame = pd.DataFrame(values, columns=METRIC_COLUMNS)
        frame.insert(0, "model", rows)
        frame.to_csv(folder / "results.csv", index=False)
        numbers.update({(cell.aligner, cell.seed, m): v for m, v in zip(rows, values, strict=True)})
    return numbers


@pytest.fixture
def cells(data_dirs) -> list[Cell]:
    grid = toy_grid(data_dirs, aligners=("mmd", "none"), seeds=2)
    return plan(dataclasses.replace(grid, base={**grid.base, "rows": "all"}))


def test_the_table_is_mean_and_std_over_seeds_of_every_row(cells, tmp_path: Path) -> None:
    numbers = _write_cells(tmp_path, cells)
    table = summary_table(tmp_path, cells)
    assert list(table["aligner"]) == ["mmd"] * len(ALL_ROWS) + ["none"] * len(ALL_ROWS)
    assert list(table["model"]) == ALL_ROWS * 2
    assert set(FEW_SHOT_ROWS) < set(table["model"])
    assert set(table["encoder"]) == {"cnn"} and set(table["variant"]) == {"full"}
    for _, row in table.iterrows():
        key = (row["aligner"], row["model"])
        seeds = [s for s in (0, 1) if (key[0], s, key[1]) in numbers]
        assert row["n_seeds"] == len(seeds) == (1 if key == ("none", "ridge") else 2)
        values = np.array([numbers[(key[0], s, key[1])] for s in seeds])
        for j, metric in enumerate(METRIC_COLUMNS):
            np.testing.assert_allclose(row[f"{metric}_mean"], values[:, j].mean(), rtol=1e-12)
            std = values[:, j].std(ddof=1) if len(seeds) > 1 else np.nan
            np.testing.assert_allclose(row[f"{metric}_std"], std, rtol=1e-12)


def test_compare_csv_keeps_the_few_shot_rows(cells, tmp_path: Path) -> None:
    _write_cells(tmp_path, cells)
    table = summary_table(tmp_path, cells)
    status = dict.fromkeys((c.key for c in cells), "ran")
    divergence = pd.DataFrame(columns=DIVERGENCE_COLUMNS)
    write_outputs(tmp_path, cells, status, table, None, divergence)  # type: ignore[arg-type]
    written = pd.read_csv(tmp_path / "compare.csv")
    pd.testing.assert_frame_equal(written, table, check_dtype=False)
    for model in FEW_SHOT_ROWS:
        assert (written["model"] == model).sum() == 2
