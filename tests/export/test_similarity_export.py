"""Export of a run with the ``similarity`` scaler: the target's dimensionless feature map and
fin-tip label scale are inside the graph, so it still reads raw samples and gives SI velocities."""

from __future__ import annotations

import numpy as np
import pytest

from dadyn.data.io import read_recording
from dadyn.experiment import (
    AE_SOURCE_HEAD,
    SOURCE_ONLY,
    Component,
    ExperimentConfig,
    ProbeRow,
    SupervisedRow,
    run_experiment,
)
from dadyn.export import Estimator, export_row
from dadyn.report.run_folder import write_run
from dadyn.report.saved import load_run
from tests.export.conftest import FAST

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def similarity_run(tmp_path_factory, data_dirs):
    config = ExperimentConfig(
        source=Component(name="ucat", params={"data_dir": str(data_dirs[0])}),
        target=Component(name="microcat", params={"data_dir": str(data_dirs[1])}),
        train=FAST,
        scaler=Component(name="similarity"),
    )
    rows = [
        SupervisedRow(SOURCE_ONLY, ("source",), seed_offset=3),
        ProbeRow(AE_SOURCE_HEAD, ("source",)),
    ]
    out = tmp_path_factory.mktemp("similarity") / "run"
    write_run(run_experiment(config, rows=rows), out, render=False)
    return out


@pytest.mark.parametrize("row", [AE_SOURCE_HEAD, SOURCE_ONLY])
def test_similarity_export_predicts_si_velocities(similarity_run, data_dirs, tmp_path, row) -> None:
    path = export_row(similarity_run, row, "onnx", tmp_path / "m.onnx")
    est = Estimator.load(path)
    run = load_run(similarity_run)
    saved = run.results["dataset"]["scaling"]
    assert saved["scaler"]["name"] == est.meta.scaler == "similarity"
    scale = np.array(saved["target"]["label_scale"])
    assert not np.allclose(scale, 1.0)
    assert est.meta.label_scale == pytest.approx(scale.tolist())
    for rid in run.recordings:
        table = read_recording(data_dirs[1] / f"{rid}.parquet").table
        out = est.estimate(table[est.columns].to_numpy())
        at = np.searchsorted(table["time"].to_numpy(), run.time(rid))
        np.testing.assert_allclose(out[at], run.predictions[row][rid], atol=1e-5, rtol=0)
