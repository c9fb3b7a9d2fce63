"""`dadyn export` and `dadyn estimate` end to end; dead reckoning against a known track."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from sklearn.metrics import root_mean_squared_error
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.data.io import read_recording, write_recording
from dadyn.data.recording import Recording
from dadyn.data.windows import WindowConfig, make_window_set
from dadyn.export import Estimator, ExportMeta
from dadyn.export.dead_reckoning import dead_reckon
from dadyn.export.estimate import estimate_log, read_log, run_window_ends
from dadyn.export.metadata import parse_meta
from dadyn.report.saved import load_run
from tests.importers.factory import LAB_MAPPING, lab_log

runner = CliRunner()


def _estimate(*args: str):
    return runner.invoke(app, ["estimate", *map(str, args)], env={"COLUMNS": "200"})


@pytest.mark.slow
def test_export_command_writes_the_model_and_its_metadata(run_dir, tmp_path) -> None:
    out = tmp_path / "m.pt"
    args = ["export", str(run_dir), "--model", "source-only", "--format", "torchscript"]
    res = runner.invoke(app, [*args, "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith("exported 'source-only' (torchscript, ")
    assert json.loads((tmp_path / "m.pt.json").read_text())["format"] == "torchscript"
    bad = runner.invoke(app, ["export", str(run_dir), "--model", "nope", "--out", str(out)])
    assert bad.exit_code == 1
    assert bad.stderr.startswith("error: no row 'nope' to export; the rows export can rebuild:")


@pytest.mark.slow
def test_estimate_writes_predictions_and_scores_them(exported, data_dirs, tmp_path) -> None:
    model = exported[("AE source head", "onnx")]
    log = data_dirs[1] / "test-000.parquet"
    out = tmp_path / "pred.csv"
    res = _estimate(model, "--input", log, "--out", out)
    assert res.exit_code == 0, res.output
    pred = pd.read_csv(out)
    assert list(pred.columns) == ["time", "vx", "vy", "wz"]
    table = read_recording(log).table
    est = Estimator.load(model).estimate(table[Estimator.load(model).columns].to_numpy())
    np.testing.assert_allclose(pred[["vx", "vy", "wz"]].to_numpy(), est[49:], rtol=0, atol=1e-7)
    np.testing.assert_allclose(pred["time"], table["time"][49:])
    truth = table.set_index("time").loc[pred["time"], "vx"].to_numpy()
    rmse = root_mean_squared_error(truth, pred["vx"])
    shown = float(re.search(r"vx RMSE (\S+) ", res.stdout).group(1))
    assert shown == pytest.approx(rmse, rel=1e-3)
    parquet = tmp_path / "pred.parquet"
    assert _estimate(model, "--input", log, "--out", parquet).exit_code == 0
    pd.testing.assert_frame_equal(pd.read_parquet(parquet), pred, check_exact=False, atol=1e-12)


@pytest.mark.slow
def test_missing_columns_are_named(exported, data_dirs, tmp_path) -> None:
    rec = read_recording(data_dirs[1] / "test-000.parquet")
    three = rec.table.drop(columns=["fin4_amp", "fin4_offset"])
    log = write_recording(Recording(meta=rec.meta, table=three), tmp_path / "three.parquet")
    res = _estimate(
        exported[("AE source head", "onnx")], "--input", log, "--out", tmp_path / "p.csv"
    )
    assert res.exit_code == 1
    assert res.stderr == (
        f"error: {log}: lacks column(s) fin4_amp, fin4_offset that the model reads\n"
    )


@pytest.mark.slow
def test_a_wrong_sample_rate_names_both_rates(exported, data_dirs, tmp_path) -> None:
    rec = read_recording(data_dirs[1] / "test-000.parquet")
    slow = rec.table.assign(time=rec.table["time"] * 2)
    meta = rec.meta.model_copy(update={"sample_rate": 25.0})
    log = write_recording(Recording(meta=meta, table=slow), tmp_path / "slow.parquet")
    res = _estimate(exported[("source-only", "onnx")], "--input", log, "--out", tmp_path / "p.csv")
    assert res.exit_code == 1
    assert "its sidecar gives a sample rate of 25 Hz, the model expects 50 Hz" in res.stderr
    assert "its time stamps give a sample rate of 25 Hz" in res.stderr
    assert not (tmp_path / "p.csv").exists()


@pytest.mark.slow
def test_a_lab_log_is_read_through_the_importer_and_dead_reckoned(exported, tmp_path) -> None:
    lab_log().to_csv(tmp_path / "lab.csv", index=False)
    (tmp_path / "map.toml").write_text(LAB_MAPPING)
    out = tmp_path / "pred.csv"
    model = exported[("AE source head", "onnx")]
    res = _estimate(model, "--input", tmp_path / "lab.csv", "--mapping", tmp_path / "map.toml",
                    "--out", out, "--robot", "labbot")  # fmt: skip
    assert res.exit_code == 0, res.output
    assert "against the log's labels: vx RMSE" in res.stdout
    found = re.search(r"final position error (\S+) %, mean (\S+) % of (\S+) m", res.stdout)
    assert found is not None and all(float(g) > 0 for g in found.groups())
    assert (tmp_path / "pred_trajectory.png").read_bytes()[:4] == b"\x89PNG"
    assert len(pd.read_csv(out)) == 1000 - 49


def _circle(n: int = 1001, rate: float = 50.0, yaw_offset: float = 0.0):
    t = np.arange(n) / rate
    v = np.tile([0.2, 0.05, 0.1], (n, 1))
    heading = 0.3 + 0.1 * t
    world = np.stack(
        [v[:, 0] * np.cos(heading) - v[:, 1] * np.sin(heading),
         v[:, 0] * np.sin(heading) + v[:, 1] * np.cos(heading)], axis=1,
    )  # fmt: skip
    origin = np.array([1.0, -2.0])
    xy = origin + np.vstack([np.zeros(2), np.cumsum(world[:-1] / rate, axis=0)])
    table = pd.DataFrame(
        {
            "time": t,
            "yaw": heading + yaw_offset,
            "pose_x": xy[:, 0],
            "pose_y": xy[:, 1],
            "pose_yaw": heading,
        }
    )
    return table, v


def test_dead_reckoning_of_the_true_velocity_follows_the_camera() -> None:
    table, v = _circle(yaw_offset=0.7)
    track = dead_reckon(table, v)
    np.testing.assert_allclose(track.estimate, track.camera, atol=1e-9)
    speed = float(np.hypot(0.2, 0.05))
    assert track.distance == pytest.approx(speed * 20.0, rel=1e-3)
    assert track.final_error_pct == pytest.approx(0.0, abs=1e-9)


def test_dead_reckoning_error_of_a_biased_speed() -> None:
    table, v = _circle()
    v[:60] = np.nan
    v[60:, :2] *= 1.1
    track = dead_reckon(table, v)
    start = table[["pose_x", "pose_y"]].to_numpy()[60]
    end = table[["pose_x", "pose_y"]].to_numpy()[-1]
    want = 10.0 * np.linalg.norm(end - start) / track.distance
    assert track.final_error_pct == pytest.approx(want, rel=1e-6)
    assert 0 < track.mean_error_pct < track.final_error_pct


def test_dead_reckoning_starts_at_the_first_pose_with_an_estimate_made_or_held() -> None:
    """Estimates at even samples, poses at odd ones (a camera slower than the estimates):
    the track starts at the first pose after the first estimate, with that estimate held."""
    table, v = _circle(yaw_offset=0.7)
    v[1::2] = np.nan
    v[:10] = np.nan
    table.loc[table.index % 2 == 0, ["pose_x", "pose_y", "pose_yaw"]] = np.nan
    track = dead_reckon(table, v)
    assert track.time[0] == table["time"].iloc[11]
    np.testing.assert_allclose(track.estimate[0], table[["pose_x", "pose_y"]].to_numpy()[11])
    # the speed is constant, so holding it loses nothing: the track follows the camera
    seen = np.isfinite(track.camera).all(axis=1)
    np.testing.assert_allclose(track.estimate[seen], track.camera[seen], atol=1e-9)


def test_dead_reckoning_needs_a_start() -> None:
    table, v = _circle()
    table["pose_x"] = np.nan
    with pytest.raises(ValueError, match="no sample has both an estimate and a camera pose"):
        dead_reckon(table, v)


def test_not_an_export_is_refused_by_estimate(tmp_path: Path, data_dirs) -> None:
    fake = tmp_path / "m.onnx"
    fake.write_bytes(b"\x00")
    res = _estimate(fake, "--input", data_dirs[1] / "test-000.parquet", "--out", tmp_path / "p.csv")
    assert res.exit_code == 1
    assert res.stderr == f"error: {fake} is not a dadyn export: no m.onnx.json beside it\n"


def _meta(**window: int) -> ExportMeta:
    return ExportMeta(
        format="onnx",
        model="fake",
        robot="toy",
        input_columns=["gyro_z"],
        input_units=["rad/s"],
        feature_names=["gyro_z"],
        sample_rate=50.0,
        scaler="zscore",
        label_scale=(1.0, 1.0, 1.0),
        run_config_hash="0",
        dadyn_version="0",
        **window,
    )


@pytest.mark.parametrize(
    ("n", "length", "stride", "horizon"), [(500, 50, 5, 10), (233, 20, 7, 3), (60, 50, 5, 10)]
)
def test_the_runs_windows_are_those_the_dataset_cuts(
    n: int, length: int, stride: int, horizon: int
) -> None:
    config = WindowConfig(length=length, stride=stride, horizon=horizon)
    sizes = (n, n + 3)
    ws = make_window_set(
        [np.zeros((k, 2)) for k in sizes],
        [np.zeros((k, 3)) for k in sizes],
        ["a", "b"],
        action_columns=slice(1, 2),
        domain=1,
        config=config,
    )
    meta = _meta(window_length=length, window_stride=stride, window_horizon=horizon)
    for k, size in enumerate(sizes):
        first = sum(sizes[:k])
        want = ws.starts[ws.recording == k].numpy() - first + length - 1
        np.testing.assert_array_equal(run_window_ends(size, meta), want)
    assert len(run_window_ends(length + horizon - 1, meta)) == 0


def test_an_export_without_the_window_stride_reads_as_the_runs_default() -> None:
    data = _meta(window_length=50).model_dump(mode="json")
    del data["window_stride"], data["window_horizon"]
    meta = parse_meta(json.dumps(data), "old.onnx.json")
    assert (meta.window_stride, meta.window_horizon) == (
        WindowConfig().stride,
        WindowConfig().horizon,
    )


_WINDOW_LINE = re.compile(
    r"at the run's windows \(50 samples every 5, label at the last; (\d+) windows\): "
    r"vx RMSE (\S+) MAE \S+ m/s; vy RMSE (\S+) MAE \S+ m/s; wz RMSE (\S+) MAE"
)


@pytest.mark.slow
@pytest.mark.parametrize("row", ["AE source head", "source-only"])
def test_estimate_on_the_test_recordings_reproduces_the_runs_rmse(
    exported, run_dir, data_dirs, tmp_path, row: str
) -> None:
    """The mean over the run's test recordings of `dadyn estimate`'s RMSE at the run's windows
    is the run's results.csv RMSE of that row, to 4 decimal digits."""
    run = load_run(run_dir)
    table = pd.read_csv(run_dir / "results.csv").set_index("model")
    model = exported[(row, "onnx")]
    est = Estimator.load(model)
    keys = ("rmse_vx", "rmse_vy", "rmse_wz")
    per_recording: dict[str, list[float]] = {k: [] for k in keys}
    for rid in run.recordings:
        log = data_dirs[1] / f"{rid}.parquet"
        res = _estimate(model, "--input", log, "--out", tmp_path / f"{rid}.csv")
        assert res.exit_code == 0, res.output
        shown = _WINDOW_LINE.search(res.stdout)
        assert shown is not None, res.stdout
        result = estimate_log(est, read_log(log))
        np.testing.assert_allclose(result.time[result.window_ends], run.time(rid), atol=1e-9)
        assert int(shown.group(1)) == len(result.window_ends) == len(run.time(rid))
        for key, text in zip(keys, shown.groups()[1:], strict=True):
            assert text == f"{result.window_metrics[key]:.4g}"
            per_recording[key].append(result.window_metrics[key])
    assert len(per_recording["rmse_vx"]) == len(run.recordings) >= 2
    for key in keys:
        assert abs(np.mean(per_recording[key]) - table.loc[row, key]) < 0.5e-4, key
