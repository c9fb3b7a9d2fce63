"""A run scored against the truth: results files, the report's tables and the noise floor."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.data.io import write_recording
from dadyn.data.recording import Recording
from dadyn.evaluate import metric_columns

runner = CliRunner()


def _truth_dirs(root: Path, toy_recordings) -> tuple[Path, Path]:
    """The toy robots as data folders whose labels are 0.02 off the ``true_*`` columns."""
    dirs = []
    for k, (name, recs) in enumerate(zip(("ucat", "microcat"), toy_recordings, strict=True)):
        rng = np.random.default_rng(k)
        folder = root / name
        folder.mkdir(parents=True)
        for r in recs:
            table = r.table.copy()
            for c in ("vx", "vy", "wz"):
                table[f"true_{c}"] = table[c]
                table[c] = table[c] + rng.normal(0, 0.02, len(table))
            write_recording(
                Recording(meta=r.meta, table=table), folder / f"{r.recording_id}.parquet"
            )
        dirs.append(folder)
    return dirs[0], dirs[1]


def _args(dirs, out: Path, *extra: str) -> list[str]:
    return [
        "run", "--rows", "baselines", "--out", str(out), "--quiet",
        "-o", f"source.params.data_dir={dirs[0]}", "-o", f"target.params.data_dir={dirs[1]}",
        *extra,
    ]  # fmt: skip


@pytest.fixture(scope="module")
def truth_run(tmp_path_factory, toy_recordings) -> tuple[Path, str]:
    root = tmp_path_factory.mktemp("truth")
    dirs = _truth_dirs(root / "robots", toy_recordings)
    out = root / "run"
    res = runner.invoke(app, _args(dirs, out, "--score-against", "truth"), env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    return out, res.stdout


def test_every_results_file_holds_the_truth_columns(truth_run) -> None:
    out, stdout = truth_run
    table = pd.read_csv(out / "results.csv")
    per = pd.read_csv(out / "results_per_recording.csv")
    for frame in (table, per):
        assert set(metric_columns("truth")) <= set(frame.columns)
        assert not set(metric_columns("clean")) & set(frame.columns)
    gyro = per[per["model"] == "gyro"]
    assert gyro["rmse_vx"].isna().all() and gyro["rmse_true_wz"].notna().all()
    assert "against the truth" in stdout
    assert "also scored against: labels" in stdout


def test_results_json_has_the_noise_floor_and_each_rows_spec(truth_run) -> None:
    out, _ = truth_run
    payload = json.loads((out / "results.json").read_text())
    floor = payload["label_noise_floor"]
    for role in ("source", "target"):
        for c in ("vx", "vy", "wz"):
            assert floor[role]["truth"][f"rmse_{c}"] == pytest.approx(0.02, rel=0.15)
    assert payload["scored_recordings"] == {"labels": 2, "truth": 2}
    assert [r["name"] for r in payload["rows"]] == ["gyro", "mean", "ridge"]
    assert payload["rows"][0]["spec"] == "dadyn.experiment.baseline_rows:GyroRow"


def test_the_report_shows_each_yardstick_and_the_floor(truth_run) -> None:
    out, _ = truth_run
    md = (out / "report.md").read_text()
    assert "### Against the truth" in md
    assert "### Label-noise floor" in md
    assert "| gyro | – | – |" in md
    html = (out / "report.html").read_text()
    assert "Against the truth" in html and "Label-noise floor" in html
    assert "Against the truth:" in (out / "results.md").read_text()


def test_a_yardstick_the_recordings_lack_is_refused_before_training(
    data_dirs, tmp_path: Path
) -> None:
    out = tmp_path / "run"
    res = runner.invoke(app, _args(data_dirs, out, "--score-against", "clean"))
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        "error: microcat's test recordings hold no score against the clean: the target's test "
        "recordings have no clean_vx, clean_vy, clean_wz columns; score against 'labels'"
    )
    assert not (out / "results.csv").exists()


def test_an_unknown_yardstick_is_refused(data_dirs, tmp_path: Path) -> None:
    res = runner.invoke(app, _args(data_dirs, tmp_path / "r", "--score-against", "camera"))
    assert res.exit_code == 1
    assert "unknown yardstick 'camera': score against one of labels, clean, truth" in res.stderr


@pytest.mark.slow
def test_truth_on_some_test_recordings_is_scored_on_those_and_said(
    tmp_path: Path, toy_recordings
) -> None:
    dirs = _truth_dirs(tmp_path / "robots", toy_recordings)
    path = dirs[1] / "test-001.parquet"
    table = pd.read_parquet(path).drop(columns=["true_vx", "true_vy", "true_wz"])
    table.to_parquet(path, index=False)
    out = tmp_path / "run"
    res = runner.invoke(app, _args(dirs, out, "--score-against", "truth"), env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "scored against the truth on 1 of 2 test recordings" in res.stdout
    payload = json.loads((out / "results.json").read_text())
    assert payload["scored_recordings"] == {"labels": 2, "truth": 1}
    per = pd.read_csv(out / "results_per_recording.csv").set_index(["model", "recording"])
    assert np.isnan(per.loc[("ridge", "test-001"), "rmse_true_vx"])
    table = pd.read_csv(out / "results.csv").set_index("model")
    assert table.loc["ridge", "rmse_true_vx"] == pytest.approx(
        per.loc[("ridge", "test-000"), "rmse_true_vx"]
    )
    assert "on 1 of 2 test recordings" in (out / "report.md").read_text()
