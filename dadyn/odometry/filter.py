"""The fused-odometry filter: one sample at a time (:class:`OdometryFilter`, on board) or a
whole log at once (:func:`run_filter`, the same numba kernels in one compiled loop).

At each sample k ≥ 1 the state is propagated over ``t_k − t_{k−1}`` with the gyro sample of
``k − 1`` (:func:`dadyn.odometry.state.predict`), then updated with what sample k holds: a
velocity estimate, a yaw, a depth, a position fix (NaN where it holds none).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from dadyn.odometry.config import OdometryConfig
from dadyn.odometry.measurements import update_depth, update_fix, update_velocity, update_yaw
from dadyn.odometry.state import BIAS, BU, BV, DEPTH, N_STATE, PSI, U, V, X, Y, predict
from dadyn.odometry.state import process_noise as _process_noise


def process_noise(config: OdometryConfig) -> np.ndarray:
    """``config``'s process-noise vector (:func:`dadyn.odometry.state.process_noise`)."""
    return _process_noise(
        config.gyro_noise,
        config.gyro_bias_walk,
        config.acceleration_noise,
        config.depth_rate_noise,
        config.velocity_bias_std,
        config.velocity_bias_time,
    )


def initial_state(
    config: OdometryConfig,
    x: float = 0.0,
    y: float = 0.0,
    heading: float = 0.0,
    depth: float = 0.0,
    velocity: tuple[float, float] = (0.0, 0.0),
    position_std: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The state and covariance at the start: the given pose (std ``position_std``, by
    default the fixes', and ``config.initial_heading_std``), the velocity, no gyro bias."""
    s = np.zeros(N_STATE)
    s[[X, Y, PSI, DEPTH, U, V]] = x, y, heading, depth, velocity[0], velocity[1]
    pos = config.fix_std if position_std is None else position_std
    var = np.zeros(N_STATE)
    var[[X, Y]] = pos**2
    var[PSI] = config.initial_heading_std**2
    var[DEPTH] = config.depth_std**2
    var[BIAS] = max(config.gyro_bias_std, 1e-9) ** 2
    var[[U, V]] = config.initial_velocity_std**2
    var[[BU, BV]] = max(config.velocity_bias_std, 1e-9) ** 2
    return s, np.diag(var)


@dataclass(frozen=True)
class Odometry:
    """One fused estimate: x, y [m], depth [m, down], heading [rad] and their variances."""

    x: float
    y: float
    depth: float
    heading: float
    covariance: np.ndarray
    """(9, 9) the state's covariance (order of :data:`dadyn.odometry.state.STATE_NAMES`)."""


class OdometryFilter:
    """The filter fed one sample at a time: :meth:`predict`, then the updates it holds."""

    def __init__(self, config: OdometryConfig, state: tuple[np.ndarray, np.ndarray]) -> None:
        self.config = config
        self.q = process_noise(config)
        self.s = np.array(state[0], dtype=np.float64)
        self.p = np.array(state[1], dtype=np.float64)

    def predict(self, dt: float, gyro_z: float) -> None:
        """Propagate over ``dt`` [s] with the gyro's z rate [rad/s]."""
        predict(self.s, self.p, dt, gyro_z, self.q)

    def update_velocity(self, vx: float, vy: float, variance: tuple[float, float] | None) -> None:
        """The estimator's body velocity; ``variance`` None: ``config.velocity_std``²."""
        var = (self.config.velocity_std**2,) * 2 if variance is None else variance
        update_velocity(self.s, self.p, vx, vy, var[0], var[1])

    def update_yaw(self, yaw: float) -> None:
        """The IMU's yaw [rad], in the filter's heading reference."""
        update_yaw(self.s, self.p, yaw, self.config.yaw_std**2)

    def update_depth(self, depth: float) -> None:
        """Depth [m, positive down]."""
        update_depth(self.s, self.p, depth, self.config.depth_std**2)

    def update_fix(self, x: float, y: float) -> bool:
        """A position fix; False when it fails ``config.fix_gate`` and is dropped."""
        gate = self.config.fix_gate or 0.0
        nis = update_fix(self.s, self.p, x, y, self.config.fix_std**2, gate)
        return gate == 0.0 or nis <= gate

    @property
    def odometry(self) -> Odometry:
        """The current estimate."""
        s = self.s
        return Odometry(float(s[X]), float(s[Y]), float(s[DEPTH]), float(s[PSI]), self.p.copy())


@njit(cache=True)
def _run(
    time: np.ndarray,
    gyro: np.ndarray,
    meas: np.ndarray,
    var: np.ndarray,
    s0: np.ndarray,
    p0: np.ndarray,
    q: np.ndarray,
    gate: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The filter over a log: ``meas`` (N, 6) vx, vy, yaw, depth, fix x, fix y and ``var``
    (N, 5) their variances (vx, vy, yaw, depth, fix), NaN where a sample holds none; fixes
    gated at ``gate`` (0: never)."""
    n = len(time)
    states = np.empty((n, N_STATE))
    covs = np.empty((n, N_STATE, N_STATE))
    s, p = s0.copy(), p0.copy()
    for k in range(n):
        if k > 0:
            predict(s, p, time[k] - time[k - 1], gyro[k - 1], q)
        m = meas[k]
        if np.isfinite(m[0]) and np.isfinite(m[1]):
            update_velocity(s, p, m[0], m[1], var[k, 0], var[k, 1])
        if np.isfinite(m[2]):
            update_yaw(s, p, m[2], var[k, 2])
        if np.isfinite(m[3]):
            update_depth(s, p, m[3], var[k, 3])
        if np.isfinite(m[4]) and np.isfinite(m[5]):
            update_fix(s, p, m[4], m[5], var[k, 4], gate)
        states[k] = s
        covs[k] = p
    return states, covs


def run_filter(
    time: np.ndarray,
    gyro: np.ndarray,
    measurements: np.ndarray,
    variances: np.ndarray,
    state: tuple[np.ndarray, np.ndarray],
    config: OdometryConfig,
) -> tuple[np.ndarray, np.ndarray]:
    """The filter over a whole log (the inputs of ``_run``, checked by the caller): (N, 9)
    states and (N, 9, 9) covariances, one per sample."""
    return _run(
        np.ascontiguousarray(time, dtype=np.float64),
        np.ascontiguousarray(gyro, dtype=np.float64),
        np.ascontiguousarray(measurements, dtype=np.float64),
        np.ascontiguousarray(variances, dtype=np.float64),
        np.array(state[0], dtype=np.float64),
        np.array(state[1], dtype=np.float64),
        process_noise(config),
        float(config.fix_gate or 0.0),
    )
