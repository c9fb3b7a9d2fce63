"""The fused-odometry filter's state and its propagation (a plain EKF, compiled with numba).

State (9), world frame x, y (counter-clockwise heading ψ from x), depth d positive down:

    s = [x, y, ψ, d, b, u, v, βu, βv]

``b`` is the gyro's z bias [rad/s]; ``u, v`` the body-frame velocity [m/s]; ``βu, βv`` the
velocity estimator's slow error [m/s] (a first-order Gauss–Markov process of std ``σβ`` and
time constant ``τβ``: a learned estimator's error is mostly a bias over a recording, not white
noise, and a filter that takes it for white noise is overconfident).

Propagation over ``Δt`` from the gyro's heading rate ``g`` (forward Euler, as dead reckoning):

    x' = x + Δt (u cos ψ − v sin ψ)        y' = y + Δt (u sin ψ + v cos ψ)
    ψ' = ψ + Δt (g − b)                    d', b', u', v' unchanged
    β' = φ β,  φ = exp(−Δt / τβ)

    P' = F P Fᵀ + Q,  F = ∂s'/∂s,
    Q = diag(0, 0, σg² Δt, qd² Δt, qb² Δt, qa² Δt, qa² Δt, σβ² (1 − φ²), σβ² (1 − φ²))

with ``σg`` the gyro's noise density, ``qb`` its bias random walk, ``qa`` the velocity's random
walk (an acceleration density) and ``qd`` the depth's (a vertical-speed density). The
kernels here work on plain float64 arrays; :mod:`dadyn.odometry.measurements` holds the
updates.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

N_STATE = 9
X, Y, PSI, DEPTH, BIAS, U, V, BU, BV = range(N_STATE)
STATE_NAMES: tuple[str, ...] = ("x", "y", "heading", "depth", "gyro_bias", "u", "v", "bu", "bv")

Q_GYRO, Q_BIAS, Q_ACC, Q_DEPTH, BIAS_STD, BIAS_TIME = range(6)
"""Indices of the process-noise vector :func:`predict` reads (see :func:`process_noise`)."""


def process_noise(
    gyro_noise: float,
    gyro_bias_walk: float,
    acceleration_noise: float,
    depth_rate_noise: float,
    velocity_bias_std: float,
    velocity_bias_time: float,
) -> np.ndarray:
    """The process-noise figures as the vector :func:`predict` reads (densities, std, s)."""
    return np.array(
        [
            gyro_noise,
            gyro_bias_walk,
            acceleration_noise,
            depth_rate_noise,
            velocity_bias_std,
            velocity_bias_time,
        ],
        dtype=np.float64,
    )


@njit(cache=True)
def predict(s: np.ndarray, p: np.ndarray, dt: float, gyro: float, q: np.ndarray) -> None:
    """Propagate ``s`` (9,) and ``p`` (9, 9) in place over ``dt`` with the gyro's ``gyro``."""
    psi, u, v = s[PSI], s[U], s[V]
    c, sn = math.cos(psi), math.sin(psi)
    phi = math.exp(-dt / q[BIAS_TIME]) if q[BIAS_TIME] > 0 else 0.0
    f = np.eye(N_STATE)
    f[X, PSI] = -dt * (u * sn + v * c)
    f[X, U] = dt * c
    f[X, V] = -dt * sn
    f[Y, PSI] = dt * (u * c - v * sn)
    f[Y, U] = dt * sn
    f[Y, V] = dt * c
    f[PSI, BIAS] = -dt
    f[BU, BU] = phi
    f[BV, BV] = phi
    s[X] += dt * (u * c - v * sn)
    s[Y] += dt * (u * sn + v * c)
    s[PSI] += dt * (gyro - s[BIAS])
    s[BU] *= phi
    s[BV] *= phi
    p[:, :] = f @ p @ f.T
    p[PSI, PSI] += q[Q_GYRO] ** 2 * dt
    p[DEPTH, DEPTH] += q[Q_DEPTH] ** 2 * dt
    p[BIAS, BIAS] += q[Q_BIAS] ** 2 * dt
    p[U, U] += q[Q_ACC] ** 2 * dt
    p[V, V] += q[Q_ACC] ** 2 * dt
    beta = q[BIAS_STD] ** 2 * (1.0 - phi * phi)
    p[BU, BU] += beta
    p[BV, BV] += beta
