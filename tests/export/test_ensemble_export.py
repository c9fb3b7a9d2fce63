"""An ensemble row's export outputs its std: parity with the run and between ONNX and torch."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dadyn.data.io import read_recording
from dadyn.experiment import PAPER_ROWS, Component, ExperimentConfig, run_experiment
from dadyn.export import Estimator, export_row
from dadyn.export.metadata import sidecar_of
from dadyn.report.run_folder import write_run
from dadyn.report.saved import load_run
from dadyn.train import TrainConfig

pytestmark = pytest.mark.slow

ROW = "source-only"


@pytest.fixture(scope="module")
def ensemble_run(tmp_path_factory, data_dirs) -> Path:
    config = ExperimentConfig(
        source=Component(name="ucat", params={"data_dir": str(data_dirs[0])}),
        target=Component(name="microcat", params={"data_dir": str(data_dirs[1])}),
        train=TrainConfig(epochs=1, batch_size=128),
        baseline_encoder={"name": "deepvl", "params": {"members": 2, "hidden": 4, "layers": 2}},
        calibration="split",
    )
    out = tmp_path_factory.mktemp("ensemble") / "run"
    write_run(
        run_experiment(config, rows=[r for r in PAPER_ROWS if r.name == ROW]), out, render=False
    )
    return out


@pytest.fixture(scope="module")
def ensemble_exports(tmp_path_factory, ensemble_run) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("ensemble-exports")
    return {
        fmt: export_row(ensemble_run, ROW, fmt, out / f"model.{suffix}")
        for fmt, suffix in (("onnx", "onnx"), ("torchscript", "pt"))
    }


def test_the_run_writes_the_std_and_the_manifest_the_size(ensemble_run) -> None:
    run = load_run(ensemble_run)
    assert set(run.stds) == {ROW}
    for rid, std in run.stds[ROW].items():
        assert std.shape == run.predictions[ROW][rid].shape and (std > 0).all()
    sizes = json.loads((ensemble_run / "manifest.json").read_text())["estimators"][ROW]
    assert sizes["parameters"] > 0 and sizes["update_ms"] > 0


@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_the_export_gives_the_runs_velocity_and_std(
    ensemble_exports, ensemble_run, data_dirs, fmt
) -> None:
    run = load_run(ensemble_run)
    meta = json.loads(sidecar_of(ensemble_exports[fmt]).read_text())
    assert meta["output_columns"] == ["vx", "vy", "wz", "std_vx", "std_vy", "std_wz"]
    est = Estimator.load(ensemble_exports[fmt])
    for rid in run.recordings:
        table = read_recording(data_dirs[1] / f"{rid}.parquet").table
        out = est.estimate(table[est.columns].to_numpy())
        at = np.searchsorted(table["time"].to_numpy(), run.time(rid))
        np.testing.assert_allclose(out[at, :3], run.predictions[ROW][rid], atol=1e-5, rtol=0)
        np.testing.assert_allclose(out[at, 3:], run.stds[ROW][rid], atol=1e-5, rtol=1e-4)


def test_onnx_and_torch_agree_on_the_std(ensemble_exports, data_dirs) -> None:
    table = read_recording(data_dirs[1] / "test-000.parquet").table
    ests = {f: Estimator.load(p) for f, p in ensemble_exports.items()}
    samples = table[ests["onnx"].columns].to_numpy()
    onnx, torch = (ests[f].estimate(samples) for f in ("onnx", "torchscript"))
    assert np.isfinite(onnx[60:, 3:]).all() and (onnx[60:, 3:] > 0).all()
    np.testing.assert_allclose(onnx[:, 3:], torch[:, 3:], atol=1e-5, rtol=1e-5)
    step = ests["onnx"]
    for row in samples[:60]:
        v = step.update(row)
    assert v is not None and v.std_vx == pytest.approx(float(onnx[59, 3]), rel=1e-4)
