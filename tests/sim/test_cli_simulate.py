"""`dadyn simulate` writes a canonical dataset and refuses to overwrite it."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.data.io import read_recording_folder
from dadyn_microcat import MICROCAT_DESCRIPTOR

runner = CliRunner()


@pytest.mark.slow
def test_simulate_writes_train_val_test(tmp_path: Path) -> None:
    out = tmp_path / "mc"
    args = ["simulate", "microcat", "--minutes", "0.5", "--seed", "3", "--out", str(out)]
    res = runner.invoke(app, [*args, "--workers", "1"], env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    recs = read_recording_folder(out, descriptor=MICROCAT_DESCRIPTOR)
    splits = [r.meta.split for r in recs]
    assert splits.count("train") >= 1 and splits.count("val") == 1 and splits.count("test") == 3
    assert all(r.meta.provenance["seed"] is not None for r in recs)
    test = [r for r in recs if r.meta.split == "test"]
    assert all(r.duration >= 180 for r in test)

    again = runner.invoke(app, [*args, "--workers", "1"])
    assert again.exit_code == 1
    assert again.stderr.strip().endswith("already exist; pass --force to overwrite")
    forced = runner.invoke(app, [*args, "--workers", "1", "--force"])
    assert forced.exit_code == 0, forced.output
    for a, b in zip(recs, read_recording_folder(out), strict=True):
        assert a.table.equals(b.table)


def test_simulate_bad_input(tmp_path: Path) -> None:
    res = runner.invoke(app, ["simulate", "ucta", "--out", str(tmp_path)])
    assert res.exit_code == 1
    assert "unknown robots plugin 'ucta'" in res.stderr
    assert "Did you mean 'ucat'?" in res.stderr
    res = runner.invoke(app, ["simulate", "ucat", "--minutes", "0", "--out", str(tmp_path)])
    assert res.exit_code == 1
    assert res.stderr.strip() == "error: --minutes must be positive, got 0"
