"""``FusedEstimator`` (the estimator streamed through the filter) and ``dadyn estimate --fuse``'s
output, against the filter over the whole log."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import dadyn
from dadyn.export.dead_reckoning import fuse_estimates
from dadyn.export.estimator import Velocity
from dadyn.export.fused import FusedEstimator
from dadyn.odometry import OdometryConfig, fuse_table
from tests.odometry.tracks import turn_table

COLUMNS = ["pressure", "roll", "pitch", "gyro_x", "gyro_y", "gyro_z"]


class _Stub:
    """An estimator's interface, its estimate read from a table (none before ``warm``)."""

    sample_rate = 50.0

    def __init__(self, velocity: np.ndarray, std: np.ndarray | None, warm: int) -> None:
        self.columns = list(COLUMNS)
        self.velocity, self.std, self.warm, self.k = velocity, std, warm, 0

    def sample_row(self, sample: np.ndarray) -> np.ndarray:
        return np.asarray(sample, dtype=np.float64)

    def update(self, row: np.ndarray) -> Velocity | None:
        k, self.k = self.k, self.k + 1
        if k < self.warm:
            return None
        vx, vy = self.velocity[k]
        if self.std is None:
            return Velocity(vx, vy, 0.0)
        return Velocity(vx, vy, 0.0, self.std[k, 0], self.std[k, 1], 0.1)

    def reset(self) -> None:
        self.k = 0


def _log() -> tuple[pd.DataFrame, np.ndarray]:
    table, _ = turn_table(20.0, 0.1, 0.05)
    table = table.drop(columns=["pose_x", "pose_y", "pose_yaw"])
    rng = np.random.default_rng(0)
    n = len(table)
    table["roll"] = 0.1 * np.sin(np.arange(n) / 7.0)
    table["pitch"] = 0.05 * np.cos(np.arange(n) / 5.0)
    table["gyro_x"] = 0.0
    table["gyro_y"] = 0.02 * rng.standard_normal(n)
    table["pressure"] += 30.0 * rng.standard_normal(n)
    velocity = np.tile([0.1, 0.0], (n, 1)) + 0.01 * rng.standard_normal((n, 2))
    return table, velocity


@pytest.mark.parametrize("with_std", [False, True])
def test_streaming_gives_the_filter_over_the_log(with_std: bool) -> None:
    table, velocity = _log()
    warm = 49
    std = np.full_like(velocity, 0.02) if with_std else None
    config = OdometryConfig()
    heading0 = float(table["yaw"].iloc[warm])
    stub = _Stub(velocity, std, warm)
    fused = FusedEstimator(stub, config, start=(0.0, 0.0, heading0))  # type: ignore[arg-type]
    out = [fused.update(row) for row in table[COLUMNS].to_numpy()]
    assert all(o is None for o in out[:warm])
    placed = velocity.copy()
    placed[:warm] = np.nan
    ref = fuse_table(table, placed, config, variance=None if std is None else std**2, log="s")
    assert ref.start == warm
    streamed = np.array([[o.x, o.y, o.depth, o.heading] for o in out[warm:]])
    expected = ref.table()[["x", "y", "depth", "heading"]].to_numpy()
    np.testing.assert_allclose(streamed, expected, atol=1e-10)
    np.testing.assert_allclose(out[-1].covariance, ref.covariance[-1], atol=1e-12)
    assert dadyn.FusedEstimator is FusedEstimator


def test_a_position_fix_pulls_the_stream_to_it() -> None:
    table, velocity = _log()
    fused = FusedEstimator(_Stub(velocity, None, 0), OdometryConfig())  # type: ignore[arg-type]
    assert not fused.fix(1.0, 1.0)
    rows = table[COLUMNS].to_numpy()
    for row in rows[:500]:
        odo = fused.update(row)
    assert odo is not None
    before = odo.covariance[0, 0]
    assert fused.fix(odo.x + 0.01, odo.y)
    after = fused.filter.odometry
    assert after.covariance[0, 0] < before
    assert after.x == pytest.approx(odo.x + 0.01, abs=2e-3)


def test_estimate_fuse_writes_the_track_beside_the_velocities(tmp_path: Path) -> None:
    table, truth = turn_table(20.0, 0.1, 0.05)
    n = len(table)
    velocity = np.full((n, 5), np.nan)
    velocity[49:, :3] = [0.1, 0.0, 0.05]
    velocity[49:, 3:] = 0.02
    cols = ["vx", "vy", "wz", "std_vx", "std_vy"]
    path, scored, _ = fuse_estimates(
        table, velocity, cols, "microcat", log="t.parquet", out=tmp_path / "p_fused.csv"
    )
    written = pd.read_csv(path)
    assert list(written.columns[:8]) == ["time", "vx", "vy", "wz", "x", "y", "depth", "heading"]
    assert {"var_x", "var_y", "cov_xy", "var_depth", "var_heading"} <= set(written.columns)
    assert scored is not None and scored.track.final_error_pct < 0.5
    np.testing.assert_allclose(written[["x", "y"]].to_numpy(), truth[49:], atol=0.01)
    assert written["time"].iloc[0] == table["time"].iloc[49]
    with pytest.raises(FileExistsError):
        fuse_estimates(table, velocity, cols, "microcat", log="t", out=path)


@pytest.mark.slow
def test_estimate_cli_fuse(exported, data_dirs, tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from dadyn.cli import app
    from dadyn.data.io import read_recording
    from dadyn.export.estimator import Estimator

    model = exported[("AE source head", "onnx")]
    log = data_dirs[1] / "test-000.parquet"
    out = tmp_path / "pred.csv"
    args = ["estimate", str(model), "--input", str(log), "--out", str(out), "--fuse"]
    res = CliRunner().invoke(app, args, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert f"fused odometry (docs/odometry.md): {tmp_path / 'pred_fused.csv'}" in res.stdout
    written = pd.read_csv(tmp_path / "pred_fused.csv")
    est = Estimator.load(model)
    table = read_recording(log).table
    velocity = est.estimate(table[est.columns].to_numpy())
    cols = list(est.meta.output_columns)
    _, _, fused = fuse_estimates(
        table, velocity, cols, est.meta.robot, log="x", out=tmp_path / "ref.csv"
    )
    np.testing.assert_allclose(written[["x", "y"]].to_numpy(), fused.xy, atol=1e-9)
    assert np.isfinite(written.drop(columns=["vx", "vy", "wz"]).to_numpy()).all()
