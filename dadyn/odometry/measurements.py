"""The fused-odometry filter's measurement models and its Kalman update (numba).

Each measurement is linear in the state of :mod:`dadyn.odometry.state`:

- *velocity* (the estimator's body-frame ``vx, vy``, variance ``σv²`` per row, or a fixed
  one): ``m = (u + βu, v + βv) + n``: the estimate is the true velocity plus its slow error;
- *yaw* (the IMU's heading, turned to the start's): ``m = ψ + n``, innovation wrapped to
  (−π, π]; an IMU without a magnetometer integrates the same gyro, so its yaw holds no
  heading information the gyro does not, and the filter leaves it out by default;
- *depth* (from pressure, ``d = (p − p_atm) / (ρ g)``): ``m = d + n``;
- *position fix* (a camera pose): ``m = (x, y) + n``; optionally gated (a fix whose squared
  Mahalanobis distance exceeds the gate is dropped; off by default: an overconfident filter
  would drop every fix and never come back).

The update (Joseph form, so that ``P`` stays symmetric positive definite):

    S = H P Hᵀ + R,  K = P Hᵀ S⁻¹,  s ← s + K (m − H s),
    P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dadyn.odometry.state import BU, BV, DEPTH, N_STATE, PSI, U, V, X, Y

FIX_GATE = 13.815510557964274
"""χ²₂ at 99.9 %: a gate for fixes (``OdometryConfig.fix_gate``)."""


@njit(cache=True)
def _update(
    s: np.ndarray, p: np.ndarray, h: np.ndarray, r: np.ndarray, innov: np.ndarray, gate: float
) -> float:
    """Update ``s``, ``p`` in place with innovation ``innov`` = m − H s; returns the squared
    Mahalanobis distance of the innovation (the update is skipped when it exceeds ``gate``,
    if ``gate`` > 0)."""
    ph = p @ h.T
    sm = h @ ph + r
    si = np.linalg.inv(sm)
    nis = float(innov @ si @ innov)
    if gate > 0 and nis > gate:
        return nis
    k = ph @ si
    s += k @ innov
    a = np.eye(N_STATE) - k @ h
    p[:, :] = a @ p @ a.T + k @ r @ k.T
    return nis


@njit(cache=True)
def update_velocity(
    s: np.ndarray, p: np.ndarray, vx: float, vy: float, var_x: float, var_y: float
) -> float:
    """The estimator's body velocity ``vx, vy`` [m/s] with variances [m²/s²]."""
    h = np.zeros((2, N_STATE))
    h[0, U] = 1.0
    h[0, BU] = 1.0
    h[1, V] = 1.0
    h[1, BV] = 1.0
    r = np.zeros((2, 2))
    r[0, 0] = var_x
    r[1, 1] = var_y
    innov = np.empty(2)
    innov[0] = vx - s[U] - s[BU]
    innov[1] = vy - s[V] - s[BV]
    return _update(s, p, h, r, innov, 0.0)


@njit(cache=True)
def update_yaw(s: np.ndarray, p: np.ndarray, yaw: float, var: float) -> float:
    """A heading measurement [rad] with variance [rad²]."""
    h = np.zeros((1, N_STATE))
    h[0, PSI] = 1.0
    r = np.full((1, 1), var)
    d = yaw - s[PSI]
    innov = np.full(1, math.atan2(math.sin(d), math.cos(d)))
    return _update(s, p, h, r, innov, 0.0)


@njit(cache=True)
def update_depth(s: np.ndarray, p: np.ndarray, depth: float, var: float) -> float:
    """A depth measurement [m, positive down] with variance [m²]."""
    h = np.zeros((1, N_STATE))
    h[0, DEPTH] = 1.0
    r = np.full((1, 1), var)
    innov = np.full(1, depth - s[DEPTH])
    return _update(s, p, h, r, innov, 0.0)


@njit(cache=True)
def update_fix(s: np.ndarray, p: np.ndarray, x: float, y: float, var: float, gate: float) -> float:
    """A position fix ``x, y`` [m] with variance [m²] per axis, dropped when its squared
    Mahalanobis distance (returned) exceeds ``gate`` (0: never)."""
    h = np.zeros((2, N_STATE))
    h[0, X] = 1.0
    h[1, Y] = 1.0
    r = np.zeros((2, 2))
    r[0, 0] = var
    r[1, 1] = var
    innov = np.empty(2)
    innov[0] = x - s[X]
    innov[1] = y - s[Y]
    return _update(s, p, h, r, innov, gate)
