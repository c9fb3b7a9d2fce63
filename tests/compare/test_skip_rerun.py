"""Skip and rerun through :func:`dadyn.compare.run_compare`, on one cell of the baseline rows
(nothing to train): a finished cell is skipped untouched, and planned again with another
config it is rerun with that config (the full grid's skip and rerun, a changed manifest
among them: ``test_execute.py``, slow)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pandas as pd

from dadyn.compare import plan, run_compare
from dadyn.compare.plan import Cell, cell_dir
from tests.compare.toy import toy_grid


def _cell(data_dirs, lr: float) -> Cell:
    """The one cell of the baseline rows' grid, trained (were there a network) at ``lr``."""
    grid = toy_grid(data_dirs, aligners=("none",), seeds=1)
    base = {**grid.base, "rows": "baselines", "train": {**grid.base["train"], "lr": lr}}
    (only,) = plan(dataclasses.replace(grid, base=base))
    return only


def test_a_finished_cell_is_skipped_and_a_changed_one_rerun(data_dirs, tmp_path: Path) -> None:
    out, cell = tmp_path / "cmp", _cell(data_dirs, 1e-3)
    assert run_compare([cell], out, workers=1).status == {cell.key: "ran"}
    folder = cell_dir(out, cell)
    results = folder / "results.json"
    written = results.stat().st_mtime_ns
    table = pd.read_csv(folder / "results.csv")

    assert run_compare([cell], out, workers=1).status == {cell.key: "skipped"}
    assert results.stat().st_mtime_ns == written

    changed = _cell(data_dirs, 0.5)
    assert changed.key == cell.key
    rerun = run_compare([changed], out, workers=1)
    assert rerun.status == {cell.key: "rerun"} and rerun.errors == {}
    assert results.stat().st_mtime_ns != written
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["config"]["train"]["lr"] == 0.5
    pd.testing.assert_frame_equal(pd.read_csv(folder / "results.csv"), table)
