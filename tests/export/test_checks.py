"""What an export estimates gets the checks of `recordings validate` (issue 25 item 2)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.data.io import write_recording
from dadyn.data.recording import Recording
from dadyn.data.validate import RecordingError, validate_recording
from dadyn.export import Estimator, ExportMeta
from dadyn.export.checks import GapWarning, OtherRobotWarning, check_recording, warn_repairs
from dadyn.export.errors import InputMismatchError
from dadyn_microcat import MICROCAT_DESCRIPTOR
from dadyn_ucat import UCAT_DESCRIPTOR
from tests.data.factory import canonical_recording

runner = CliRunner()


def _meta(robot: str = "microcat", columns: tuple[str, ...] = ("gyro_z", "acc_x")) -> ExportMeta:
    return ExportMeta(
        format="onnx",
        model="fake",
        robot=robot,
        input_columns=list(columns),
        input_units=["rad/s", "m/s^2"][: len(columns)],
        feature_names=list(columns),
        sample_rate=50.0,
        window_length=10,
        scaler="zscore",
        label_scale=(1.0, 1.0, 1.0),
        run_config_hash="0",
        dadyn_version="0",
    )


class _Backend:
    """A stand-in export: the window's last gyro_z as vx, zeros else."""

    def __init__(self, meta: ExportMeta) -> None:
        self.meta = meta

    def run(self, windows: np.ndarray) -> np.ndarray:
        out = np.zeros((len(windows), 3), dtype=np.float32)
        out[:, 0] = windows[:, -1, 0]
        return out


def _microcat(n_rows: int = 400) -> Recording:
    return canonical_recording("r1", robot="microcat", n_rows=n_rows)


def _validate_errors(rec: Recording, descriptor=MICROCAT_DESCRIPTOR) -> list[str]:
    return [str(i) for i in validate_recording(rec, source="r1.csv", descriptor=descriptor)]


def test_a_spike_of_1e300_is_refused_as_validate_refuses_it() -> None:
    rec = _microcat()
    table = rec.table.copy()
    table.loc[100, "acc_x"] = 1e300
    spiked = Recording(rec.meta, table)
    expected = _validate_errors(spiked)
    assert expected and "acc_x" in expected[0]
    with pytest.raises(RecordingError) as info:
        check_recording(spiked, _meta(), source="r1.csv")
    assert str(info.value).splitlines() == expected


def test_labels_in_cm_per_s_are_refused_with_the_fix() -> None:
    rec = _microcat()
    table = rec.table.assign(vx=rec.table["vx"] * 100, vy=rec.table["vy"] * 100)
    with pytest.raises(RecordingError, match=r"column 'vx'.*give speeds in m/s \(cm/s × 0.01\)"):
        check_recording(Recording(rec.meta, table), _meta(), source="r1.csv")


def test_a_log_of_another_robot_is_refused_unless_robot_says_so() -> None:
    ucat = canonical_recording("r1", robot="ucat", n_rows=400)
    with pytest.raises(InputMismatchError) as info:
        check_recording(ucat, _meta(), source="r1.csv", sidecar="r1.json")
    assert str(info.value) == (
        "r1.json: field 'robot' is 'ucat', but the model reads 'microcat' samples; estimate a "
        "'microcat' log, or pass --robot ucat to run this one through the model anyway"
    )
    with pytest.warns(OtherRobotWarning, match="a 'ucat' log through a model exported for"):
        check_recording(ucat, _meta(), source="r1.csv", sidecar="r1.json", robot="ucat")


def test_robot_checks_against_that_robots_descriptor() -> None:
    ucat = canonical_recording("r1", robot="ucat", n_rows=400)
    fast = Recording(ucat.meta, ucat.table.assign(vx=ucat.table["vx"] * 4))
    assert _validate_errors(fast, UCAT_DESCRIPTOR) == []
    micro = fast.meta.model_copy(update={"robot": "microcat"})
    assert _validate_errors(Recording(micro, fast.table), MICROCAT_DESCRIPTOR) != []
    with pytest.warns(OtherRobotWarning):
        check_recording(fast, _meta(), source="r1.csv", robot="ucat")
    with pytest.raises(RecordingError, match="robot 'microcat'"):
        check_recording(Recording(micro, fast.table), _meta(), source="r1.csv")


def test_an_estimator_given_a_table_runs_the_same_checks() -> None:
    est = Estimator(_Backend(_meta()))
    rec = _microcat()
    good = est.estimate(rec.table)
    np.testing.assert_array_equal(good[9:, 0], rec.table["gyro_z"].to_numpy(np.float32)[9:])
    table = rec.table.copy()
    table.loc[100, "acc_x"] = 1e300
    with pytest.raises(RecordingError, match="table: column 'acc_x', row 100"):
        est.estimate(table)
    with pytest.raises(InputMismatchError, match=r"lacks column\(s\) acc_x"):
        est.estimate(rec.table.drop(columns=["acc_x"]))


def test_repairs_are_counted() -> None:
    samples = np.ones((30, 2))
    samples[[3, 4, 20], 1] = np.nan
    velocity = np.zeros((30, 3))
    velocity[:9] = np.nan
    velocity[[21, 22]] = np.nan
    with pytest.warns(GapWarning) as record:
        warn_repairs(samples, velocity, 10, 5, "log.csv")
    assert str(record[0].message) == (
        "log.csv: 3 of 30 samples have a missing or non-finite value (each held for up to 5 "
        "samples); 2 samples after the first window got no estimate"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warn_repairs(np.ones((30, 2)), np.zeros((30, 3)), 10, 5, "log.csv")


@pytest.mark.slow
def test_estimate_cli_refuses_cm_per_s_and_another_robots_log(
    exported, data_dirs, tmp_path
) -> None:
    from dadyn.data.io import read_recording

    model = exported[("AE source head", "onnx")]
    rec = read_recording(data_dirs[1] / "test-000.parquet")
    cm = rec.table.assign(vx=rec.table["vx"] * 100, vy=rec.table["vy"] * 100)
    log = write_recording(Recording(rec.meta, cm), tmp_path / "cm.parquet")
    args = ["estimate", str(model), "--out", str(tmp_path / "p.csv"), "--input"]
    res = runner.invoke(app, [*args, str(log)])
    assert res.exit_code == 1 and "give speeds in m/s (cm/s × 0.01)" in res.stderr
    assert "Traceback" not in res.output and not (tmp_path / "p.csv").exists()
    spiked = rec.table.copy()
    spiked.loc[100, "acc_x"] = 1e300
    log = write_recording(Recording(rec.meta, spiked), tmp_path / "spike.parquet")
    res = runner.invoke(app, [*args, str(log)])
    assert res.exit_code == 1
    assert res.stderr.startswith(f"error: {log}: column 'acc_x', row 100: acc_x reaches 1e+300")
    other = rec.meta.model_copy(update={"robot": "ucat"})
    log = write_recording(Recording(other, rec.table), tmp_path / "u.parquet")
    res = runner.invoke(app, [*args, str(log)])
    assert res.exit_code == 1
    assert res.stderr.strip().endswith("pass --robot ucat to run this one through the model anyway")
    res = runner.invoke(app, [*args, str(log), "--robot", "ucat"])
    assert res.exit_code == 0, res.output
    assert "warning: " in res.stderr and "as --robot says" in res.stderr
