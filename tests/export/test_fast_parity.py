"""A fast guard of export parity: a one-epoch supervised row, exported to ONNX and
TorchScript, predicts at the run's windows what the run predicted."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dadyn.data.io import read_recording
from dadyn.experiment import SOURCE_ONLY, Component, ExperimentConfig, SupervisedRow, run_experiment
from dadyn.experiment.config import HeadConfig
from dadyn.export import Estimator, export_row
from dadyn.report.run_folder import write_run
from dadyn.report.saved import load_run
from tests.export.conftest import FAST


def _one_row_run(out: Path, data_dirs, wz_from: str = "model") -> Path:
    config = ExperimentConfig(
        source=Component(name="ucat", params={"data_dir": str(data_dirs[0])}),
        target=Component(name="microcat", params={"data_dir": str(data_dirs[1])}),
        train=FAST,
        head=HeadConfig(wz_from=wz_from),
    )
    rows = [SupervisedRow(SOURCE_ONLY, ("source",), seed_offset=3)]
    write_run(run_experiment(config, rows=rows), out, render=False)
    return out


@pytest.fixture(scope="module")
def one_row_run(tmp_path_factory, data_dirs) -> Path:
    return _one_row_run(tmp_path_factory.mktemp("fast-run") / "run", data_dirs)


@pytest.mark.parametrize(("fmt", "suffix"), [("onnx", "onnx"), ("torchscript", "pt")])
def test_the_export_predicts_what_the_run_predicted(
    one_row_run, data_dirs, tmp_path, fmt, suffix
) -> None:
    check_parity(one_row_run, data_dirs, tmp_path / f"m.{suffix}", fmt)


@pytest.mark.parametrize("wz_from", ["gyro-residual", pytest.param("gyro", marks=pytest.mark.slow)])
def test_a_gyro_anchored_yaw_rate_exports_as_the_run_computed_it(
    data_dirs, tmp_path, wz_from
) -> None:
    run_dir = _one_row_run(tmp_path / "run", data_dirs, wz_from)
    est = check_parity(run_dir, data_dirs, tmp_path / "m.onnx", "onnx")
    table = read_recording(data_dirs[1] / "test-000.parquet").table
    out = est.estimate(table[est.columns].to_numpy())
    ok = ~np.isnan(out[:, 2])
    gyro = table["gyro_z"].to_numpy()[ok]
    if wz_from == "gyro":
        np.testing.assert_allclose(out[ok, 2], gyro, atol=1e-6)
    else:
        assert np.abs(out[ok, 2] - gyro).max() > 1e-4


def check_parity(
    run_dir: Path, data_dirs, path: Path, fmt: str, row: str = SOURCE_ONLY
) -> Estimator:
    """Export ``row`` and check it predicts, at every window the run scored, what the run
    predicted (1e-5)."""
    est = Estimator.load(export_row(run_dir, row, fmt, path))
    run = load_run(run_dir)
    for rid in run.recordings:
        table = read_recording(data_dirs[1] / f"{rid}.parquet").table
        out = est.estimate(table[est.columns].to_numpy())
        at = np.searchsorted(table["time"].to_numpy(), run.time(rid))
        np.testing.assert_allclose(out[at], run.predictions[row][rid], atol=1e-5, rtol=0)
    return est
