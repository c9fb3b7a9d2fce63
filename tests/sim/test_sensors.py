"""Sensor models: error processes, IMU, attitude estimate, pressure and camera."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import welch

from dadyn.robot import G0, RobotDescriptor
from dadyn.sim.params import DEFAULT_SENSOR_MODEL, HydroParams
from dadyn.sim.sensors import (
    Motion,
    gauss_markov,
    random_walk,
    simulate_camera,
    simulate_imu,
    simulate_pressure,
)

from .helpers import ROBOTS


def _static(seconds: float, rate: float, *, roll: float = 0.0, pitch: float = 0.0) -> Motion:
    n = round(seconds * rate) + 1
    cr, sr, cp, sp = (
        math.cos(roll / 2),
        math.sin(roll / 2),
        math.cos(pitch / 2),
        math.sin(pitch / 2),
    )
    quat = np.tile([cr * cp, sr * cp, cr * sp, -sr * sp], (n, 1))
    pos = np.tile([0.0, 0.0, -1.0], (n, 1))
    return Motion(
        time=np.arange(n) / rate,
        pos=pos,
        quat=quat,
        nu=np.zeros((n, 6)),
        nudot=np.zeros((n, 6)),
        theta=np.zeros((n, 4)),
    )


def test_gauss_markov_is_stationary_with_its_correlation_time() -> None:
    rng = np.random.default_rng(0)
    dt, tau, sigma = 0.01, 0.5, 2.0
    x = gauss_markov(rng, 400_000, dt, sigma, tau, dims=2)
    assert x.std(axis=0) == pytest.approx([sigma, sigma], rel=0.03)
    lag = round(tau / dt)
    rho = np.mean(x[:-lag] * x[lag:]) / np.mean(x * x)
    assert rho == pytest.approx(math.exp(-1.0), abs=0.03)


def test_random_walk_variance_grows_linearly() -> None:
    rng = np.random.default_rng(1)
    x = random_walk(rng, 1001, 0.1, 0.3, dims=4000)
    assert x[0] == pytest.approx(np.zeros(4000))
    assert x[-1].var() == pytest.approx(0.3**2 * 100.0, rel=0.06)


def test_imu_noise_density_matches_the_datasheet(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    """Welch estimate of the gyro and accelerometer white noise at rest = datasheet density."""
    descriptor, _ = robot
    spec = descriptor.sensors.imu
    motion = _static(600.0, spec.rate)
    imu = simulate_imu(motion, spec, DEFAULT_SENSOR_MODEL, np.random.default_rng(2))
    for reading, bias, density in (
        (imu.gyro, imu.gyro_bias, spec.gyro_noise_density),
        (imu.acc_body - [0, 0, G0], imu.acc_bias, spec.acc_noise_density),
    ):
        f, p = welch(reading - bias, fs=spec.rate, nperseg=2048, axis=0)
        band = (f > 2.0) & (f < 0.4 * spec.rate)
        assert np.sqrt(p[band].mean(axis=0)) == pytest.approx([density] * 3, rel=0.05)


def test_attitude_estimate_error_has_the_stated_size(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    descriptor, _ = robot
    spec = descriptor.sensors.imu
    motion = _static(3000.0, spec.rate, roll=0.2, pitch=-0.1)
    imu = simulate_imu(motion, spec, DEFAULT_SENSOR_MODEL, np.random.default_rng(3))
    assert np.std(imu.roll - 0.2) == pytest.approx(spec.attitude_noise, rel=0.1)
    assert np.std(imu.pitch + 0.1) == pytest.approx(spec.attitude_noise, rel=0.1)


@pytest.mark.slow
def test_without_magnetometer_the_heading_drifts() -> None:
    """Micro-CAT integrates its residual gyro bias (several °/min); U-CAT's magnetometer-aided
    heading only random-walks."""
    seconds, spread = 300.0, {}
    for name in ("ucat", "microcat"):
        spec = ROBOTS[name][0].sensors.imu
        motion = _static(seconds, spec.rate)
        finals = []
        for seed in range(40):
            imu = simulate_imu(motion, spec, DEFAULT_SENSOR_MODEL, np.random.default_rng(seed))
            finals.append(imu.yaw[-1])
        spread[name] = float(np.sqrt(np.mean(np.square(finals))))
    u_spec, m_spec = ROBOTS["ucat"][0].sensors.imu, ROBOTS["microcat"][0].sensors.imu
    assert spread["ucat"] == pytest.approx(u_spec.heading_random_walk * math.sqrt(seconds), rel=0.3)
    expected = math.hypot(m_spec.gyro_turn_on_bias * seconds, m_spec.heading_random_walk * 17.3)
    assert spread["microcat"] == pytest.approx(expected, rel=0.3)
    assert math.degrees(spread["microcat"]) / (seconds / 60) > 2.0


def test_gravity_is_removed_in_the_heading_frame() -> None:
    """A tilted robot at rest with a noise-free IMU reports zero heading-frame acceleration."""
    descriptor, _ = ROBOTS["microcat"]
    spec = descriptor.sensors.imu.model_copy(
        update={
            k: 0.0
            for k in (
                "gyro_noise_density",
                "gyro_bias_instability",
                "gyro_bias_random_walk",
                "gyro_turn_on_bias",
                "acc_noise_density",
                "acc_bias_instability",
                "acc_bias_random_walk",
                "acc_turn_on_bias",
                "attitude_noise",
                "heading_random_walk",
            )
        }
    )
    motion = _static(2.0, spec.rate, roll=0.3, pitch=-0.4)
    imu = simulate_imu(motion, spec, DEFAULT_SENSOR_MODEL, np.random.default_rng(0))
    assert np.abs(imu.acc_heading()).max() < 1e-12
    assert np.linalg.norm(imu.acc_body, axis=1) == pytest.approx(G0)


def test_pressure_is_hydrostatic_slow_and_quantised(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    descriptor, hydro = robot
    spec = descriptor.sensors.pressure
    motion = _static(120.0, descriptor.sensors.imu.rate)
    grid = np.arange(0.0, 120.0 + 1e-9, 1.0 / descriptor.sample_rate)
    p = simulate_pressure(motion, grid, spec, hydro, DEFAULT_SENSOR_MODEL, np.random.default_rng(4))
    depth = 1.0 - hydro.pressure_port[2]
    assert p.mean() == pytest.approx(DEFAULT_SENSOR_MODEL.p_atm + hydro.rho * G0 * depth, abs=30.0)
    assert np.allclose(p / spec.resolution, np.round(p / spec.resolution))
    changes = np.count_nonzero(np.diff(p))
    assert changes <= spec.rate * 120.0
    assert np.std(np.diff(p[np.flatnonzero(np.diff(p)) + 1])) > spec.noise


def test_camera_frames_dropouts_and_outliers(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    descriptor, _ = robot
    spec = descriptor.sensors.camera
    rate = descriptor.sample_rate
    seconds = 1200.0
    motion = _static(seconds, descriptor.sensors.imu.rate)
    grid = np.arange(0.0, seconds + 1e-9, 1.0 / rate)
    pose = simulate_camera(motion, grid, spec, DEFAULT_SENSOR_MODEL, np.random.default_rng(5))
    seen = np.isfinite(pose[:, 0])
    assert np.array_equal(seen, np.isfinite(pose[:, 2]))
    frame_rows = np.unique(np.round(np.arange(int(seconds * spec.rate) + 1) * rate / spec.rate))
    assert set(np.flatnonzero(seen)) <= set(frame_rows.astype(int))
    assert seen.sum() / frame_rows.size == pytest.approx(1.0 - spec.dropout_fraction, abs=0.04)
    err = np.hypot(pose[seen, 0], pose[seen, 1])
    gross = err > 10 * spec.pose_noise
    assert gross.mean() == pytest.approx(spec.outlier_fraction, abs=0.006)
    assert np.median(err) < 2 * spec.pose_noise
    assert np.all(np.abs(pose[seen, 2]) <= math.pi)
