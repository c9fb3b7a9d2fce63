"""The filter over a table: known tracks, position fixes, consistency (NEES), the streaming
path against the compiled loop, the heading rate."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from dadyn.odometry import (
    NEES_BAND,
    OdometryConfig,
    OdometryFilter,
    fraction_in_band,
    fuse_table,
    initial_state,
    position_nees,
)
from dadyn.odometry.runner import heading_rate
from tests.odometry.tracks import RATE, turn_table


def _velocity(n: int, vx: float, vy: float = 0.0) -> np.ndarray:
    return np.tile([vx, vy], (n, 1)).astype(float)


def test_straight_track_matches_the_analytic_one() -> None:
    table, truth = turn_table(60.0, 0.1, 0.0)
    track = fuse_table(table, _velocity(len(table), 0.1), OdometryConfig(), log="straight")
    np.testing.assert_allclose(track.xy, truth, atol=1e-9)
    np.testing.assert_allclose(track.table()["depth"], 0.5, atol=1e-9)


def test_circle_matches_the_analytic_one_to_the_euler_step() -> None:
    speed, rate, seconds = 0.1, 0.1, 63.0
    table, truth = turn_table(seconds, speed, rate)
    track = fuse_table(table, _velocity(len(table), speed), OdometryConfig(), log="circle")
    bound = speed * rate * (1 / RATE) * seconds
    assert np.abs(track.xy - truth).max() < bound
    assert np.abs(track.xy - truth).max() > 0
    np.testing.assert_allclose(track.table()["heading"], table["yaw"], atol=1e-9)


def test_a_position_fix_shrinks_the_covariance() -> None:
    table, _ = turn_table(60.0, 0.1, 0.05)
    vel = _velocity(len(table), 0.1)
    free = fuse_table(table, vel, OdometryConfig(), log="t").table()
    fixed = fuse_table(table, vel, OdometryConfig(fix_every=10.0), log="t").table()
    assert fixed["var_x"].iloc[-1] < 0.1 * free["var_x"].iloc[-1]
    k = int(np.flatnonzero(fixed["var_x"] < free["var_x"])[0])
    # the first fix: the median of the poses over [10, 10.5) s, at the middle one
    assert fixed["time"].iloc[k] == pytest.approx(10.24)
    assert fixed["var_x"].iloc[k] < 0.5 * fixed["var_x"].iloc[k - 1]


def test_given_fixes_outside_the_table_are_refused_inside_used() -> None:
    table, truth = turn_table(30.0, 0.1, 0.05)
    vel = _velocity(len(table), 0.12)
    fixes = np.array([[15.0, truth[750, 0], truth[750, 1]]])
    track = fuse_table(table, vel, OdometryConfig(), fixes=fixes, log="t")
    assert np.linalg.norm(track.xy[750] - truth[750]) < 0.01


def test_a_camera_outlier_does_not_make_the_fix() -> None:
    table, truth = turn_table(30.0, 0.1, 0.05)
    table.loc[501, ["pose_x", "pose_y"]] += 2.0
    vel = _velocity(len(table), 0.12)
    track = fuse_table(table, vel, OdometryConfig(fix_every=10.0), log="t")
    k = int(np.searchsorted(track.time, 10.24))
    assert np.linalg.norm(track.xy[k] - truth[k]) < 0.01


def test_a_gated_fix_far_from_the_prediction_is_dropped() -> None:
    config = OdometryConfig(fix_gate=13.8)
    f = OdometryFilter(config, initial_state(config))
    for _ in range(50):
        f.predict(0.02, 0.0)
    assert not f.update_fix(5.0, 5.0)
    assert f.odometry.x == 0.0
    assert f.update_fix(0.001, 0.0)
    assert OdometryFilter(OdometryConfig(), initial_state(OdometryConfig())).update_fix(5.0, 5.0)


def _noisy_run(config: OdometryConfig, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """One seeded draw of the filter's own noise model on a known circle: the fused track's
    position NEES against the truth."""
    rng = np.random.default_rng(seed)
    speed, rate, seconds = 0.08, 0.05, 120.0
    table, truth = turn_table(seconds, speed, rate)
    n, dt = len(table), 1 / RATE
    bias = config.gyro_bias_std * rng.standard_normal()
    gyro_noise = config.gyro_noise / np.sqrt(dt) * rng.standard_normal(n)
    table["gyro_z"] = rate + bias + gyro_noise
    phi = np.exp(-dt / config.velocity_bias_time)
    beta = np.empty((n, 2))
    beta[0] = config.velocity_bias_std * rng.standard_normal(2)
    step = config.velocity_bias_std * np.sqrt(1 - phi**2)
    for k in range(1, n):
        beta[k] = phi * beta[k - 1] + step * rng.standard_normal(2)
    vel = _velocity(n, speed) + beta + config.velocity_std * rng.standard_normal((n, 2))
    # the truth above has the continuous heading; the filter steps forward Euler
    return position_nees(fuse_table(table, vel, config, log="mc"), truth, 0.0), truth


@pytest.mark.slow
def test_nees_lies_in_the_band_on_the_filters_own_noise_model() -> None:
    config = OdometryConfig(initial_velocity_std=0.03)
    nees = np.concatenate([_noisy_run(config, seed)[0][50:] for seed in range(40)])
    inside = fraction_in_band(nees)
    assert inside >= 0.90
    assert NEES_BAND[0] < np.median(nees) < NEES_BAND[1]


def test_an_overconfident_filter_leaves_the_band() -> None:
    truth_config = OdometryConfig(initial_velocity_std=0.03)
    table, truth = turn_table(120.0, 0.08, 0.05)
    rng = np.random.default_rng(3)
    vel = _velocity(len(table), 0.08) + [0.02, -0.01] + 0.03 * rng.standard_normal((len(table), 2))
    over = truth_config.model_copy(update={"velocity_bias_std": 1e-4})
    nees = position_nees(fuse_table(table, vel, over, log="mc"), truth, 0.0)
    assert fraction_in_band(nees) < 0.5


def test_the_streaming_filter_gives_the_compiled_loops_numbers() -> None:
    table, _ = turn_table(10.0, 0.1, 0.05)
    table = table.drop(columns=["pressure"])
    rng = np.random.default_rng(0)
    vel = _velocity(len(table), 0.1) + 0.01 * rng.standard_normal((len(table), 2))
    vel[1::3] = np.nan
    config = OdometryConfig()
    track = fuse_table(table, vel, config, log="s")
    f = OdometryFilter(config, initial_state(config, 1.0, -2.0, 0.3, 0.0, tuple(vel[0])))
    time = table["time"].to_numpy()
    for k in range(len(table)):
        if k:
            f.predict(time[k] - time[k - 1], 0.05)
        if np.isfinite(vel[k]).all():
            f.update_velocity(vel[k, 0], vel[k, 1], None)
        np.testing.assert_allclose(f.s, track.state[k], atol=1e-12)
    np.testing.assert_allclose(f.odometry.covariance, track.covariance[-1], atol=1e-15)


def test_the_gyro_alone_keeps_the_position_and_grows_its_variance() -> None:
    table, _ = turn_table(30.0, 0.1, 0.05)
    track = fuse_table(table, None, OdometryConfig(), log="g").table()
    np.testing.assert_allclose(track[["x", "y"]].to_numpy(), [[1.0, -2.0]] * len(track))
    assert track["var_x"].iloc[-1] > 100 * track["var_x"].iloc[0]
    np.testing.assert_allclose(track["heading"], table["yaw"], atol=1e-9)


def test_heading_rate_is_the_euler_rate() -> None:
    from scipy.spatial.transform import Rotation

    roll, pitch, yaw, omega = 0.3, -0.2, 1.0, np.array([0.7, 0.05, 0.1])
    table = pd.DataFrame(
        {"gyro_y": [omega[1]], "gyro_z": [omega[2]], "roll": [roll], "pitch": [pitch]}
    )
    # the reference: the ZYX yaw of R·exp(ω dt), differentiated numerically
    r0 = Rotation.from_euler("ZYX", [yaw, pitch, roll])
    dt = 1e-6
    r1 = r0 * Rotation.from_rotvec(omega * dt)
    expected = (r1.as_euler("ZYX")[0] - yaw) / dt
    assert heading_rate(table, "h")[0] == pytest.approx(expected, rel=1e-4)
    assert heading_rate(table[["gyro_z"]], "h")[0] == omega[2]
