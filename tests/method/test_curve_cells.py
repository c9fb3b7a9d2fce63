"""A curve's cells follow a compare cell's completion rule: a changed or unreadable
``results.csv`` is rerun with one line (never a traceback), and a cell whose folder vanishes
while the curve runs is rerun once, else named failed with a non-zero exit."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from typer.testing import CliRunner

import dadyn.execution.grid as grid
from dadyn.cli import app
from dadyn.integrity import write_marker
from dadyn.run_folder import RunFolder
from tests.method.toy import toy_cli_args

pytestmark = pytest.mark.slow
"""Every test trains curve cells."""

runner = CliRunner()
VICTIM = "min0-seed0"


def _curve(data_dirs, out: Path) -> Any:
    args = ["curve", *toy_cli_args(data_dirs, out), "--minutes", "0", "--seeds", "2"]
    return runner.invoke(app, args, env={"COLUMNS": "200"})


@pytest.fixture(scope="module")
def curved(data_dirs, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("curve") / "curve"
    res = _curve(data_dirs, out)
    assert res.exit_code == 0, res.output
    assert "cells: 2 run, 0 skipped" in res.stdout
    return out


def _copy(curved: Path, tmp_path: Path) -> Path:
    out = tmp_path / "curve"
    shutil.copytree(curved, out)
    return out


def test_a_finished_cell_is_skipped_and_an_edited_one_rerun(
    curved, data_dirs, tmp_path: Path
) -> None:
    out = _copy(curved, tmp_path)
    again = _curve(data_dirs, out)
    assert again.exit_code == 0 and "cells: 0 run, 2 skipped" in again.stdout, again.output
    results = out / "cells" / VICTIM / "results.csv"
    table = pd.read_csv(results)
    table.loc[0, "rmse_vx"] = 0.0001
    table.to_csv(results, index=False)
    res = _curve(data_dirs, out)
    assert res.exit_code == 0, res.output
    assert res.stderr.strip().splitlines() == [
        f"warning: cell {VICTIM} runs again: {results} changed since it was written"
    ]
    assert "cells: 1 run, 1 skipped" in res.stdout
    assert (out / "curve.csv").read_bytes() == (curved / "curve.csv").read_bytes()


def test_a_non_number_in_a_vouched_results_csv_is_one_line_and_rerun(
    curved, data_dirs, tmp_path: Path
) -> None:
    """The hostile trial's case: a non-number in a cell's ``results.csv`` (here with a marker
    that vouches for it, as an older dadyn's folder has none) gave pandas' "agg function
    failed" traceback."""
    out = _copy(curved, tmp_path)
    folder = out / "cells" / VICTIM
    table = pd.read_csv(folder / "results.csv").astype({"rmse_vx": object})
    table.loc[1, "rmse_vx"] = "fast"
    table.to_csv(folder / "results.csv", index=False)
    write_marker(folder)
    res = _curve(data_dirs, out)
    assert res.exit_code == 0, res.output
    assert res.stderr.strip().splitlines() == [
        f"warning: cell {VICTIM} runs again: {folder / 'results.csv'}: column 'rmse_vx', row 1: "
        "'fast' is not a number"
    ]
    assert (out / "curve.csv").read_bytes() == (curved / "curve.csv").read_bytes()


def _vanishing(monkeypatch: pytest.MonkeyPatch, out: Path, times: int) -> list[int]:
    """Delete the finished cell :data:`VICTIM`'s folder after each of the first ``times``
    batches of cells the executor runs."""
    calls: list[int] = []
    run_cells = grid._run_cells

    def run_then_delete(todo: Any, *args: Any) -> None:
        run_cells(todo, *args)
        calls.append(len(todo))
        if len(calls) <= times:
            shutil.rmtree(out / "cells" / VICTIM)

    monkeypatch.setattr(grid, "_run_cells", run_then_delete)
    return calls


def test_a_cell_deleted_while_the_curve_runs_is_rerun_once(
    curved, data_dirs, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = _copy(curved, tmp_path)
    RunFolder(out / "cells" / "min0-seed1").complete_marker.unlink()
    calls = _vanishing(monkeypatch, out, times=1)
    res = _curve(data_dirs, out)
    assert res.exit_code == 0, res.output
    assert calls == [1, 1]
    assert res.stderr.strip().splitlines() == [
        f"warning: cell {VICTIM} runs again: {out / 'cells' / VICTIM} is missing"
    ]
    assert "cells: 2 run, 0 skipped" in res.stdout
    assert (out / "curve.csv").read_bytes() == (curved / "curve.csv").read_bytes()


def test_a_cell_that_keeps_vanishing_is_named_failed(
    curved, data_dirs, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = _copy(curved, tmp_path)
    RunFolder(out / "cells" / "min0-seed1").complete_marker.unlink()
    _vanishing(monkeypatch, out, times=2)
    (out / "curve.csv").unlink()
    res = _curve(data_dirs, out)
    assert res.exit_code == 1, res.output
    missing = out / "cells" / VICTIM
    assert res.stderr.strip().splitlines() == [
        f"warning: cell {VICTIM} runs again: {missing} is missing",
        "error: 1 of 2 curve cells failed (the others are kept; rerun to retry): "
        f"{VICTIM}: its folder changed after it finished: {missing} is missing",
    ]
    assert not (out / "curve.csv").exists()
