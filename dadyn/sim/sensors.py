"""Sensor models: IMU with an EKF-like attitude output, pressure, and camera marker poses.

All work on the true motion sampled at the IMU rate (:class:`Motion`) and draw their errors from
a seeded generator:

- *IMU*: gyro ``ω + b + n`` and accelerometer ``f + b + n`` (``f = a − g`` the specific force at
  the origin, ``a = ν̇ + ω × v``) with white noise ``σ = density · √(rate / 2)`` (the density
  over the Nyquist band), a bias made of a turn-on offset, a Gauss–Markov bias instability and a
  random walk;
- *attitude*: roll and pitch = truth + a Gauss–Markov error of the descriptor's ``attitude_noise``;
  heading = truth + a random walk, plus the integral of the gyro's z bias when there is no
  magnetometer (so Micro-CAT's yaw drifts); the canonical acceleration is the measured specific
  force rotated with the *estimated* roll and pitch into the heading frame, minus gravity;
- *pressure*: ``p_atm + ρ g depth + ½ ρ C_p |v|² +`` white noise + drift, quantised, at its own
  rate, then held (zero-order) onto the sample grid;
- *camera*: a frame at the sample row nearest each frame time; pose = true (x, y, yaw) + noise
  (position noise grows with a slowly varying marker range), burst dropouts and outliers
  ("flips").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import decimate, lfilter

from dadyn.robot import G0, CameraSpec, ImuSpec, PressureSpec
from dadyn.sim.params import HydroParams, SensorModel


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to (−π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(angle), 2.0 * np.pi)


@dataclass(frozen=True)
class Motion:
    """True motion at the output (IMU) rate.

    Attributes
    ----------
    time
        (N,) [s].
    pos, quat, nu, nudot
        (N, 3) world position (z up), (N, 4) quaternion body→world (w, x, y, z), (N, 6) body
        velocity ν, (N, 6) its derivative ν̇.
    theta
        (N, n) servo angles.
    """

    time: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    nu: np.ndarray
    nudot: np.ndarray
    theta: np.ndarray

    @property
    def rate(self) -> float:
        return 1.0 / float(self.time[1] - self.time[0])

    def rotation(self) -> np.ndarray:
        """(N, 3, 3) body→world rotation matrices."""
        w, x, y, z = self.quat.T
        return np.stack(
            [
                np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
            ],
            axis=1,
        )

    def euler(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """ZYX roll, pitch, yaw [rad] (yaw in (−π, π])."""
        w, x, y, z = self.quat.T
        roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return roll, pitch, wrap(yaw)

    def specific_force(self, g: float = G0) -> np.ndarray:
        """(N, 3) what an accelerometer at the origin feels, body frame: ``ν̇ + ω × v − Rᵀ g``."""
        v, w = self.nu[:, :3], self.nu[:, 3:]
        up = self.rotation()[:, 2, :]
        return self.nudot[:, :3] + np.cross(w, v) + g * up

    def planar_velocity(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Horizontal velocity in the heading frame and the yaw rate ψ̇: what the labels estimate."""
        rot = self.rotation()
        world = np.einsum("nij,nj->ni", rot, self.nu[:, :3])
        roll, pitch, yaw = self.euler()
        c, s = np.cos(yaw), np.sin(yaw)
        vx = c * world[:, 0] + s * world[:, 1]
        vy = -s * world[:, 0] + c * world[:, 1]
        q, r = self.nu[:, 4], self.nu[:, 5]
        wz = (q * np.sin(roll) + r * np.cos(roll)) / np.cos(pitch)
        return vx, vy, wz


def gauss_markov(
    rng: np.random.Generator, n: int, dt: float, sigma: float, tau: float, dims: int = 1
) -> np.ndarray:
    """(n, dims) stationary first-order Gauss–Markov process of std ``sigma``, time ``tau``."""
    if sigma == 0.0:
        return np.zeros((n, dims))
    a = math.exp(-dt / tau)
    drive = sigma * math.sqrt(1.0 - a * a) * rng.standard_normal((n, dims))
    drive[0] *= 1.0 / math.sqrt(1.0 - a * a)
    return lfilter([1.0], [1.0, -a], drive, axis=0)


def random_walk(
    rng: np.random.Generator, n: int, dt: float, sigma: float, dims: int = 1
) -> np.ndarray:
    """(n, dims) random walk from 0 with increments of std ``sigma √dt``."""
    if sigma == 0.0:
        return np.zeros((n, dims))
    steps = sigma * math.sqrt(dt) * rng.standard_normal((n, dims))
    steps[0] = 0.0
    return np.cumsum(steps, axis=0)


def white_sigma(density: float, rate: float) -> float:
    """Discrete white-noise std for a one-sided noise density over the Nyquist band."""
    return density * math.sqrt(rate / 2.0)


@dataclass(frozen=True)
class ImuOutput:
    """IMU readings and the attitude estimate, at the IMU rate."""

    gyro: np.ndarray
    acc_body: np.ndarray
    roll: np.ndarray
    pitch: np.ndarray
    yaw: np.ndarray
    gyro_bias: np.ndarray
    acc_bias: np.ndarray

    def acc_heading(self, g: float = G0) -> np.ndarray:
        """(N, 3) measured specific force in the estimated heading frame, gravity removed."""
        cr, sr = np.cos(self.roll), np.sin(self.roll)
        cp, sp = np.cos(self.pitch), np.sin(self.pitch)
        fx, fy, fz = self.acc_body.T
        ax = cp * fx + sp * sr * fy + sp * cr * fz
        ay = cr * fy - sr * fz
        az = -sp * fx + cp * sr * fy + cp * cr * fz - g
        return np.column_stack([ax, ay, az])


def _bias(
    rng: np.random.Generator,
    n: int,
    dt: float,
    turn_on: float,
    instability: float,
    walk: float,
    tau: float,
) -> np.ndarray:
    return (
        turn_on * rng.standard_normal((1, 3))
        + gauss_markov(rng, n, dt, instability, tau, 3)
        + random_walk(rng, n, dt, walk, 3)
    )


def simulate_imu(
    motion: Motion,
    spec: ImuSpec,
    model: SensorModel,
    rng: np.random.Generator,
    g: float = G0,
) -> ImuOutput:
    """Gyro, accelerometer and EKF-like attitude at the motion's rate (= the IMU rate)."""
    n, dt = motion.time.size, 1.0 / motion.rate
    gyro_bias = _bias(
        rng,
        n,
        dt,
        spec.gyro_turn_on_bias,
        spec.gyro_bias_instability,
        spec.gyro_bias_random_walk,
        model.bias_time,
    )
    acc_bias = _bias(
        rng,
        n,
        dt,
        spec.acc_turn_on_bias,
        spec.acc_bias_instability,
        spec.acc_bias_random_walk,
        model.bias_time,
    )
    gyro = (
        motion.nu[:, 3:]
        + gyro_bias
        + white_sigma(spec.gyro_noise_density, motion.rate) * rng.standard_normal((n, 3))
    )
    acc = (
        motion.specific_force(g)
        + acc_bias
        + white_sigma(spec.acc_noise_density, motion.rate) * rng.standard_normal((n, 3))
    )
    roll, pitch, yaw = motion.euler()
    tilt_err = gauss_markov(rng, n, dt, spec.attitude_noise, model.attitude_error_time, 2)
    heading_err = random_walk(rng, n, dt, spec.heading_random_walk)[:, 0]
    if not spec.has_magnetometer:
        heading_err = heading_err + np.cumsum(gyro_bias[:, 2]) * dt
    return ImuOutput(
        gyro=gyro,
        acc_body=acc,
        roll=roll + tilt_err[:, 0],
        pitch=pitch + tilt_err[:, 1],
        yaw=wrap(yaw + heading_err),
        gyro_bias=gyro_bias,
        acc_bias=acc_bias,
    )


def to_grid(x: np.ndarray, factor: int) -> np.ndarray:
    """Bring IMU-rate samples to the sample grid: zero-phase FIR anti-alias, then every
    ``factor``-th sample (the first sample is kept)."""
    if factor == 1:
        return x
    return decimate(x, factor, ftype="fir", zero_phase=True, axis=0)


def simulate_pressure(
    motion: Motion,
    grid: np.ndarray,
    spec: PressureSpec,
    hydro: HydroParams,
    model: SensorModel,
    rng: np.random.Generator,
    g: float = G0,
) -> np.ndarray:
    """Absolute pressure [Pa] sampled at ``spec.rate`` and held onto the times ``grid``."""
    t_p = np.arange(0.0, motion.time[-1] + 1e-9, 1.0 / spec.rate)
    rot_z = motion.rotation()[:, 2, :]
    depth = -(motion.pos[:, 2] + rot_z @ np.asarray(hydro.pressure_port))
    speed2 = np.einsum("ij,ij->i", motion.nu[:, :3], motion.nu[:, :3])
    depth_p = np.interp(t_p, motion.time, depth)
    speed2_p = np.interp(t_p, motion.time, speed2)
    p = (
        model.p_atm
        + hydro.rho * g * depth_p
        + 0.5 * hydro.rho * hydro.pressure_coefficient * speed2_p
        + spec.noise * rng.standard_normal(t_p.size)
        + random_walk(rng, t_p.size, 1.0 / spec.rate, spec.drift)[:, 0]
    )
    if spec.resolution > 0:
        p = np.round(p / spec.resolution) * spec.resolution
    held = np.floor(grid * spec.rate + 1e-6).astype(int)
    return p[np.clip(held, 0, p.size - 1)]


def _dropouts(
    rng: np.random.Generator, t_end: float, fraction: float, burst: tuple[float, float]
) -> list[tuple[float, float]]:
    """Dropout intervals: bursts of uniform length, exponential gaps, ``fraction`` of time."""
    if fraction <= 0:
        return []
    mean_burst = 0.5 * (burst[0] + burst[1])
    mean_gap = mean_burst * (1.0 - fraction) / fraction
    out, t = [], rng.exponential(mean_gap)
    while t < t_end:
        length = rng.uniform(*burst)
        out.append((t, t + length))
        t += length + rng.exponential(mean_gap)
    return out


def camera_rows(n_rows: int, sample_rate: float, camera_rate: float) -> np.ndarray:
    """Indices of the sample rows that camera frames land on (the row nearest each frame)."""
    n_frames = math.floor((n_rows - 1) / sample_rate * camera_rate + 1e-9) + 1
    rows = np.unique(np.round(np.arange(n_frames) * sample_rate / camera_rate).astype(int))
    return rows[rows < n_rows]


def simulate_camera(
    motion: Motion,
    grid: np.ndarray,
    spec: CameraSpec,
    model: SensorModel,
    rng: np.random.Generator,
) -> np.ndarray:
    """(len(grid), 3) marker poses (x, y, yaw) on the sample grid, NaN on rows without a frame.

    ``grid`` must be a subset of ``motion.time``'s sampling (every k-th sample).
    """
    sample_rate = 1.0 / float(grid[1] - grid[0])
    rows = camera_rows(grid.size, sample_rate, spec.rate)
    t = grid[rows]
    step = round(motion.rate / sample_rate)
    idx = rows * step
    _, _, yaw = motion.euler()
    true = np.column_stack([motion.pos[idx, 0], motion.pos[idx, 1], yaw[idx]])

    mean, spread, tau = model.camera_range
    dist = mean + gauss_markov(rng, t.size, 1.0 / spec.rate, spread, tau)[:, 0]
    dist = np.clip(dist, *model.camera_range_limits)
    pose = true.copy()
    pose[:, :2] += (spec.pose_noise * dist)[:, None] * rng.standard_normal((t.size, 2))
    pose[:, 2] += spec.yaw_noise * rng.standard_normal(t.size)

    outlier = rng.uniform(size=t.size) < spec.outlier_fraction
    k = int(outlier.sum())
    angle = rng.uniform(0.0, 2.0 * np.pi, k)
    size = dist[outlier] * rng.uniform(*model.outlier_position, k)
    pose[outlier, 0] += size * np.cos(angle)
    pose[outlier, 1] += size * np.sin(angle)
    pose[outlier, 2] += rng.choice([-1.0, 1.0], k) * rng.uniform(*model.outlier_yaw, k)

    seen = np.ones(t.size, dtype=bool)
    for a, b in _dropouts(rng, float(grid[-1]), spec.dropout_fraction, spec.dropout_burst):
        seen &= ~((t >= a) & (t < b))
    out = np.full((grid.size, 3), np.nan)
    out[rows[seen]] = pose[seen]
    out[:, 2] = wrap(out[:, 2])
    return out
