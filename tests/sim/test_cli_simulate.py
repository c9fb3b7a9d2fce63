"""`dadyn simulate` writes a canonical dataset and refuses to overwrite it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.data.io import read_recording_folder
from dadyn.sim.params import DEFAULT_SETTINGS
from dadyn.sim.scaling import scaled_descriptor, scaled_hydro
from dadyn_microcat import MICROCAT_DESCRIPTOR
from dadyn_ucat.descriptor import UCAT_DESCRIPTOR
from dadyn_ucat.hydrodynamics import UCAT_HYDRO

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


def test_simulate_scaled_copy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[dict[str, object]] = []

    def fake_simulate(descriptor: object, hydro: object, **kwargs: object) -> list[Path]:
        calls.append({"descriptor": descriptor, "hydro": hydro, **kwargs})
        return []

    monkeypatch.setattr("dadyn.sim.dataset.simulate_dataset", fake_simulate)
    out = tmp_path / "half"
    args = ["simulate", "ucat", "-o", "scale=0.5", "--minutes", "2", "--out", str(out)]
    res = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "ucat@0.5: 0 recordings" in res.stdout
    (call,) = calls
    assert call["descriptor"] == scaled_descriptor(UCAT_DESCRIPTOR, 0.5)
    assert call["descriptor"].length == pytest.approx(UCAT_DESCRIPTOR.length / 2)
    assert call["hydro"] == scaled_hydro(UCAT_HYDRO, 0.5)
    assert call["minutes"] == 2 and call["seed"] == 0


@pytest.mark.parametrize(
    ("override", "lines"),
    [
        (
            "scale=5",
            [
                "error: invalid parameters for robots plugin 'ucat': "
                "robot.params.scale: Input should be less than or equal to 3 (got 5)",
            ],
        ),
        (
            "fins=2",
            [
                "error: invalid parameters for robots plugin 'ucat': "
                "robot.params.fins: Extra inputs are not permitted (got 2)",
            ],
        ),
        (
            "minutes=1",
            ["error: -o minutes: dadyn simulate does not take the robot's minutes; use --minutes"],
        ),
        ("seed=4", ["error: -o seed: dadyn simulate does not take the robot's seed; use --seed"]),
        (
            "data_dir=x",
            ["error: -o data_dir: dadyn simulate does not take the robot's data_dir; use --out"],
        ),
        (
            "=1",
            ["error: override '=1' is not of the form key=value; give the key before '=': <key>=1"],
        ),
    ],
)
def test_simulate_bad_override(tmp_path: Path, override: str, lines: list[str]) -> None:
    res = runner.invoke(app, ["simulate", "ucat", "-o", override, "--out", str(tmp_path / "o")])
    assert res.exit_code == 1
    assert res.stderr.strip().splitlines() == lines
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("args", "labels"),
    [
        ([], "poses"),
        (["--labels", "fused"], "fused"),
        (["-o", "labels=fused"], "fused"),
        (["--labels", "fused", "-o", "labels=fused"], "fused"),
        (["--labels", "poses"], "poses"),
    ],
)
def test_simulate_labels_reach_the_simulator(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, args: list[str], labels: str
) -> None:
    calls: list[dict[str, object]] = []

    def fake_simulate(descriptor: object, hydro: object, **kwargs: object) -> list[Path]:
        calls.append(kwargs)
        return []

    monkeypatch.setattr("dadyn.sim.dataset.simulate_dataset", fake_simulate)
    cmd = ["simulate", "microcat", "-o", "label_smoothing_window=0.5", *args]
    res = runner.invoke(app, [*cmd, "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    (call,) = calls
    expected = {"labels": labels, "label_smoothing_window": 0.5}
    assert call["settings"] == DEFAULT_SETTINGS.model_copy(update=expected)


def test_simulate_labels_that_disagree_are_refused(tmp_path: Path) -> None:
    args = ["simulate", "ucat", "--labels", "poses", "-o", "labels=fused"]
    res = runner.invoke(app, [*args, "--out", str(tmp_path / "o")])
    assert res.exit_code == 1
    assert res.stderr.strip() == "error: --labels poses and -o labels=fused disagree; give one"
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_simulate_fused_changes_only_the_labels(tmp_path: Path) -> None:
    """The same seed with ``--labels fused`` gives the same sensors, poses and truth, other
    labels on the same rows, and says so in the provenance."""
    out = {}
    for labels in ("poses", "fused"):
        out[labels] = tmp_path / labels
        args = ["simulate", "microcat", "--minutes", "0.5", "--seed", "3", "--workers", "1"]
        res = runner.invoke(app, [*args, "--labels", labels, "--out", str(out[labels])])
        assert res.exit_code == 0, res.output
    poses, fused = (read_recording_folder(out[k], descriptor=MICROCAT_DESCRIPTOR) for k in out)
    for a, b in zip(poses, fused, strict=True):
        kept = [c for c in a.table.columns if c not in ("vx", "vy", "wz") and "clean" not in c]
        pd.testing.assert_frame_equal(a.table[kept], b.table[kept], check_exact=True)
        assert a.table["vx"].isna().equals(b.table["vx"].isna())
        assert not np.allclose(a.table["wz"].dropna(), b.table["wz"].dropna())
        assert (a.meta.provenance["labels"], b.meta.provenance["labels"]) == ("poses", "fused")
