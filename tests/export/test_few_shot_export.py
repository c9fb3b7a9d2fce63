"""Rows that fine-tune or adapt a pre-trained network, and the mean and ridge rows, export
through their spec's graph form and predict, at the run's windows, what the run predicted; a
row without one is refused."""

from __future__ import annotations

from pathlib import Path

import pytest

from dadyn.errors import ExportError
from dadyn.experiment import (
    ADAPTED,
    FINE_TUNED,
    MEAN,
    RIDGE,
    AdapterRow,
    Component,
    ExperimentConfig,
    FineTuneRow,
    MeanRow,
    RidgeRow,
    run_experiment,
)
from dadyn.export import export_row
from dadyn.report.run_folder import write_run
from tests.export.conftest import FAST
from tests.export.test_fast_parity import check_parity


@pytest.fixture(scope="module")
def few_shot_run(tmp_path_factory, data_dirs) -> Path:
    config = ExperimentConfig(
        source=Component(name="ucat", params={"data_dir": str(data_dirs[0])}),
        target=Component(name="microcat", params={"data_dir": str(data_dirs[1])}),
        train=FAST,
        rows="paper,few-shot,baselines",
    )
    rows = [
        FineTuneRow(FINE_TUNED, ("target",), part="all", lr_scale=0.1, epochs=1),
        AdapterRow(ADAPTED, ("target",), epochs=1),
        MeanRow(MEAN, ("source",)),
        RidgeRow(RIDGE, ("target",)),
    ]
    out = tmp_path_factory.mktemp("few-shot") / "run"
    write_run(run_experiment(config, rows=rows), out)
    return out


@pytest.mark.parametrize("row", [FINE_TUNED, ADAPTED, MEAN, RIDGE])
def test_a_pre_trained_row_exports_what_the_run_predicted(
    few_shot_run, data_dirs, tmp_path, row
) -> None:
    check_parity(few_shot_run, data_dirs, tmp_path / "m.onnx", "onnx", row)


def test_a_row_without_a_graph_form_is_refused_with_the_rows_that_have_one(
    few_shot_run, tmp_path
) -> None:
    with pytest.raises(
        ExportError,
        match=r"row 'gyro' \(GyroRow\) has no on-board graph form.*"
        r"'source-only, residual adapter', 'mean', 'ridge'$",
    ):
        export_row(few_shot_run, "gyro", "onnx", tmp_path / "m.onnx")
    with pytest.raises(ExportError, match=r"no row 'nope' to export; the rows export can"):
        export_row(few_shot_run, "nope", "onnx", tmp_path / "m.onnx")
