"""`dadyn curve --minutes` that is no finite number, or too large to hold, is one line before
any cell trains (issue 25 item 5)."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from tests.method.toy import toy_cli_args

runner = CliRunner()


@pytest.mark.parametrize(
    ("minutes", "message"),
    [
        ("inf", "error: --minutes must be finite numbers, got 'inf'"),
        ("0,nan", "error: --minutes must be finite numbers, got '0,nan'"),
        ("1e308", "a training label budget of 1e+308 min (--target-minutes) is more than"),
    ],
)
def test_curve_minutes_that_are_no_finite_budget_are_one_line(
    data_dirs, tmp_path: Path, minutes: str, message: str
) -> None:
    out = tmp_path / "curve"
    args = ["curve", *toy_cli_args(data_dirs, out), "--minutes", minutes, "--seeds", "1"]
    res = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert res.exit_code == 1
    lines = res.output.strip().splitlines()
    assert len(lines) == 1, res.output
    assert message in lines[0]
    assert not (out / "cells").exists()
