"""A fast guard of the run folder: what ``write_run`` writes, ``load_run`` and ``dadyn report``
read back unchanged (baseline rows: no network to train)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.experiment import ExperimentConfig, run_experiment
from dadyn.report.run_folder import write_run
from dadyn.report.saved import load_run
from dadyn.run_folder import RunFolder

runner = CliRunner()


@pytest.fixture(scope="module")
def baseline_run(posed_data, tmp_path_factory):
    results = run_experiment(ExperimentConfig(rows="baselines"), data=posed_data)
    out = tmp_path_factory.mktemp("round-trip") / "run"
    write_run(results, out)
    return results, out


def test_a_written_run_reads_back_as_it_was(baseline_run) -> None:
    results, out = baseline_run
    assert RunFolder(out).is_complete()
    saved = load_run(out)
    pd.testing.assert_frame_equal(
        saved.table.reset_index(drop=True), results.table.reset_index(drop=True), check_dtype=False
    )
    assert saved.predictions.keys() == results.predictions.keys()
    for model, by_recording in results.predictions.items():
        for rid, values in by_recording.items():
            np.testing.assert_array_equal(saved.predictions[model][rid], values)


def test_dadyn_report_renders_the_saved_run_again(baseline_run) -> None:
    _, out = baseline_run
    (out / "report.md").unlink()
    res = runner.invoke(app, ["report", str(out)])
    assert res.exit_code == 0, res.output
    report = (out / "report.md").read_text()
    assert "ridge" in report and "gyro" in report
