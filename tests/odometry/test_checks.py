"""Bad input to the filter: one line each, naming the log and the column; never a NaN track."""

from __future__ import annotations

import numpy as np
import pytest

from dadyn.errors import DadynError
from dadyn.odometry import OdometryConfig, OdometryInputError, from_descriptor, fuse_table
from dadyn.robot import G0
from tests.odometry.tracks import P_ATM, turn_table


def _refused(table, vel, *, log="dive-7.parquet", **kw) -> str:
    with pytest.raises(OdometryInputError) as err:
        fuse_table(table, vel, OdometryConfig(), log=log, **kw)
    assert isinstance(err.value, DadynError)
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(log)
    return message


def _inputs():
    table, truth = turn_table(20.0, 0.1, 0.05)
    return table, np.tile([0.1, 0.0], (len(table), 1)), truth


def test_a_time_base_that_jumps() -> None:
    table, vel, _ = _inputs()
    table.loc[400:, "time"] += 2.0
    message = _refused(table, vel)
    assert "column 'time', row 400" in message and "jumps from 7.98 to 10 s" in message


def test_a_time_base_that_goes_back() -> None:
    table, vel, _ = _inputs()
    table.loc[100, "time"] = table.loc[98, "time"]
    assert "column 'time', row 100" in _refused(table, vel)


@pytest.mark.parametrize("bad", [0.0, np.nan, -1e-4])
def test_a_variance_that_is_zero_nan_or_negative(bad: float) -> None:
    table, vel, _ = _inputs()
    var = np.full_like(vel, 1e-4)
    var[30, 1] = bad
    message = _refused(table, vel, variance=var)
    assert "column 'vy_var', row 30" in message and "must be finite and > 0" in message


def test_a_variance_without_a_velocity_is_not_read() -> None:
    table, vel, _ = _inputs()
    var = np.full_like(vel, 1e-4)
    vel[30], var[30] = np.nan, np.nan
    assert np.isfinite(fuse_table(table, vel, OdometryConfig(), variance=var).state).all()


def test_depth_with_the_wrong_sign_convention() -> None:
    table, vel, _ = _inputs()
    table["pressure"] = -(table["pressure"] - P_ATM)
    message = _refused(table, vel)
    assert "column 'pressure'" in message and "above the surface" in message


def test_gauge_pressure_is_refused() -> None:
    table, vel, _ = _inputs()
    table["pressure"] = 1000.0 * G0 * 0.5
    assert "median depth of -9.83 m" in _refused(table, vel)


@pytest.mark.parametrize("when", [-1.0, 25.0])
def test_a_position_fix_outside_the_log(when: float) -> None:
    table, vel, _ = _inputs()
    message = _refused(table, vel, fixes=np.array([[5.0, 0.0, 0.0], [when, 0.0, 0.0]]))
    assert "column 'fix_time', row 1" in message and "outside the log's time (0–20 s)" in message


def test_a_gyro_gap_is_refused_not_a_nan_track() -> None:
    table, vel, _ = _inputs()
    table.loc[55, "gyro_z"] = np.nan
    assert "column 'gyro_z', row 55: nan is not finite" in _refused(table, vel)


def test_gaps_in_velocity_and_pressure_leave_a_finite_track() -> None:
    table, vel, _ = _inputs()
    vel[100:400] = np.nan
    table.loc[200:300, "pressure"] = np.nan
    track = fuse_table(table, vel, OdometryConfig(), log="gaps").table()
    assert np.isfinite(track.to_numpy()).all()


def test_no_start_sample() -> None:
    table, vel, _ = _inputs()
    assert "no sample has a velocity estimate and a camera pose" in _refused(table, vel * np.nan)


def test_figures_come_from_the_descriptor() -> None:
    from dadyn_microcat.descriptor import MICROCAT_DESCRIPTOR as DESCRIPTOR

    imu = DESCRIPTOR.sensors.imu
    config = from_descriptor(DESCRIPTOR, fix_every=5.0)
    assert config.gyro_noise == imu.gyro_noise_density
    assert config.gyro_bias_std == pytest.approx(
        np.hypot(imu.gyro_turn_on_bias, imu.gyro_bias_instability)
    )
    assert config.yaw_updates is imu.has_magnetometer
    assert config.fix_std == DESCRIPTOR.sensors.camera.pose_noise
    assert config.fix_every == 5.0
