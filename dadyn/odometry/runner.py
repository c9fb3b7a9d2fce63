"""The fused-odometry filter over a log's table: inputs checked, the start placed, the
measurements laid on the samples, the track and its consistency (NEES) against a reference.

The track starts at the first sample with a velocity estimate, made there or held from an
earlier sample (and a camera pose, where the log has poses: dead reckoning's start), at the
camera's pose there (else at the origin, heading the IMU's yaw).
Depth updates come at the pressure sensor's rate (the first sample of each of its periods:
the canonical table holds each reading over several samples). Position fixes come at given
time stamps, or from the camera every ``fix_every`` seconds after the start: the median of
its poses over ``fix_window`` seconds from the period's first pose (robust to the camera's
outliers), at the middle one of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.stats import chi2

from dadyn.odometry.checks import (
    OdometryInputError,
    check_depth,
    check_finite,
    check_fixes,
    check_time,
    check_variance,
)
from dadyn.odometry.config import OdometryConfig
from dadyn.odometry.filter import initial_state, run_filter
from dadyn.odometry.state import DEPTH, PSI, X, Y

NEES_BAND = (float(chi2.ppf(0.025, 2)), float(chi2.ppf(0.975, 2)))
"""The two-sided χ²₂ 95 % band of the position NEES."""

VARIANCE_COLUMNS = ("vx_var", "vy_var")


@dataclass(frozen=True)
class FusedTrack:
    """The filter's track from its start sample on."""

    time: np.ndarray
    state: np.ndarray
    """(N, 9) states (:data:`dadyn.odometry.state.STATE_NAMES`)."""
    covariance: np.ndarray
    """(N, 9, 9) their covariances."""
    start: int
    """The index of the first sample in the log's table."""

    @property
    def xy(self) -> np.ndarray:
        """(N, 2) x, y [m]."""
        return self.state[:, [X, Y]]

    def table(self) -> pd.DataFrame:
        """``time, x, y, depth, heading`` and their variances (``var_*``, ``cov_xy``)."""
        c = self.covariance
        return pd.DataFrame(
            {
                "time": self.time,
                "x": self.state[:, X],
                "y": self.state[:, Y],
                "depth": self.state[:, DEPTH],
                "heading": self.state[:, PSI],
                "var_x": c[:, X, X],
                "var_y": c[:, Y, Y],
                "cov_xy": c[:, X, Y],
                "var_depth": c[:, DEPTH, DEPTH],
                "var_heading": c[:, PSI, PSI],
            }
        )


def position_nees(track: FusedTrack, reference: np.ndarray, reference_std: float) -> np.ndarray:
    """Per sample, eᵀ (P_xy + σ² I)⁻¹ e with e the track's position minus ``reference`` ((N,
    2), NaN where none; its own noise ``reference_std``); NaN where no reference."""
    e = track.xy - reference
    cov = track.covariance[:, :2, :2] + reference_std**2 * np.eye(2)
    ok = np.isfinite(e).all(axis=1)
    out = np.full(len(e), np.nan)
    out[ok] = np.einsum("ni,nij,nj->n", e[ok], np.linalg.inv(cov[ok]), e[ok])
    return out


def fraction_in_band(nees: np.ndarray, band: tuple[float, float] = NEES_BAND) -> float:
    """The fraction of the finite ``nees`` values inside ``band``."""
    v = nees[np.isfinite(nees)]
    return float(((v >= band[0]) & (v <= band[1])).mean()) if len(v) else float("nan")


def _first_per_period(
    time: np.ndarray, ok: np.ndarray, period: float, origin: float, skip_first: bool
) -> np.ndarray:
    """The first sample where ``ok`` of each ``period`` seconds from ``origin`` (none of the
    first period with ``skip_first``)."""
    idx = np.flatnonzero(ok)
    if not len(idx):
        return idx
    bins = np.floor((time[idx] - origin) / period + 1e-9)
    first = np.concatenate([[True], bins[1:] != bins[:-1]])
    out = idx[first]
    return out[bins[first] > 0] if skip_first else out


def heading_rate(table: pd.DataFrame, log: str) -> np.ndarray:
    """The gyro's heading rate ψ̇ = (ω_y sin φ + ω_z cos φ) / cos θ from ``gyro_y``,
    ``gyro_z`` and the IMU's ``roll`` φ and ``pitch`` θ, or ``gyro_z`` alone where the table
    lacks them (a fin-driven robot's roll and pitch oscillate together with its rates, and
    ``gyro_z`` alone then drifts: docs/odometry.md)."""
    if "gyro_z" not in table.columns:
        raise OdometryInputError(f"{log}: lacks column 'gyro_z' that the filter propagates with")
    columns = ("gyro_y", "gyro_z", "roll", "pitch")
    if not all(c in table.columns for c in columns):
        gz = table["gyro_z"].to_numpy(float)
        check_finite(log, "gyro_z", gz)
        return gz
    wy, wz, roll, pitch = (table[c].to_numpy(float) for c in columns)
    for column, values in zip(columns, (wy, wz, roll, pitch), strict=True):
        check_finite(log, column, values)
    return (wy * np.sin(roll) + wz * np.cos(roll)) / np.cos(pitch)


def _start(table: pd.DataFrame, held: np.ndarray, has_poses: bool, log: str) -> int:
    """The first sample with an estimate (made there or held) and a pose where poses exist."""
    ok = np.isfinite(held).all(axis=1)
    if has_poses:
        ok &= np.isfinite(table[["pose_x", "pose_y", "pose_yaw"]].to_numpy(float)).all(axis=1)
    found = np.flatnonzero(ok)
    if not len(found):
        what = "a velocity estimate and a camera pose" if has_poses else "a velocity estimate"
        raise OdometryInputError(f"{log}: no sample has {what} to start the filter from")
    return int(found[0])


def _depth(table: pd.DataFrame, config: OdometryConfig, log: str) -> np.ndarray:
    """Depth updates from ``pressure`` at the sensor's rate, NaN elsewhere."""
    n = len(table)
    if "pressure" not in table.columns:
        return np.full(n, np.nan)
    depth = config.depth(table["pressure"].to_numpy(float))
    check_depth(log, "pressure", depth, config.depth_sign_tolerance)
    out = np.full(n, np.nan)
    time = table["time"].to_numpy(float)
    at = _first_per_period(time, np.isfinite(depth), 1.0 / config.pressure_rate, time[0], False)
    out[at] = depth[at]
    return out


def fuse_table(
    table: pd.DataFrame,
    velocity: np.ndarray | None,
    config: OdometryConfig,
    *,
    variance: np.ndarray | None = None,
    fixes: np.ndarray | None = None,
    log: str = "log",
) -> FusedTrack:
    """The filter over ``table`` (``time``, ``gyro_z``; ``gyro_y``, ``roll``, ``pitch``,
    ``pressure``, ``yaw`` and camera poses where it has them; :func:`heading_rate`) with
    ``velocity`` ((N, ≥2) vx, vy per sample, NaN where no estimate; None: the gyro alone, no
    velocity updates) and its ``variance`` ((N, 2); None: the fixed ``config.velocity_std``).
    ``fixes``: (M, 3) time, x, y of position fixes, else the camera's every
    ``config.fix_every`` s (or none).

    Raises
    ------
    OdometryInputError
        Bad input (:mod:`dadyn.odometry.checks`), or no sample to start from.
    """
    n = len(table)
    time = table["time"].to_numpy(float)
    check_time(log, time)
    gyro = heading_rate(table, log)
    has_poses = all(c in table.columns for c in ("pose_x", "pose_y", "pose_yaw"))
    gyro_only = velocity is None
    vel = np.zeros((n, 2)) if gyro_only else np.asarray(velocity, float)[:, :2]
    held = pd.DataFrame(vel).ffill().to_numpy()
    s = _start(table, held, has_poses, log)
    meas = np.full((n, 6), np.nan)
    var = np.full((n, 5), np.nan)
    if not gyro_only:
        meas[:, :2] = vel
        given = np.isfinite(vel).all(axis=1)
        if variance is None:
            var[:, :2] = config.velocity_std**2
        else:
            variance = np.asarray(variance, float)
            for j, column in enumerate(VARIANCE_COLUMNS):
                check_variance(log, column, variance[:, j], given)
            var[:, :2] = variance[:, :2]
    depth = _depth(table, config, log)
    meas[:, 3], var[:, 3] = depth, config.depth_std**2
    if has_poses:
        pose = table[["pose_x", "pose_y", "pose_yaw"]].to_numpy(float)
        x0, y0, heading0 = pose[s]
    else:
        x0 = y0 = 0.0
        heading0 = float(table["yaw"].iloc[s]) if "yaw" in table.columns else 0.0
    if config.yaw_updates and "yaw" in table.columns:
        yaw = table["yaw"].to_numpy(float)
        meas[:, 2], var[:, 2] = yaw - yaw[s] + heading0, config.yaw_std**2
    at = _fix_samples(table, time, s, fixes, config, log, has_poses)
    if at is not None:
        meas[at[0], 4:6], var[at[0], 4] = at[1], config.fix_std**2
    later = depth[s:][np.isfinite(depth[s:])]
    d0 = float(later[0]) if len(later) else 0.0
    v0 = (0.0, 0.0) if gyro_only else (float(held[s, 0]), float(held[s, 1]))
    state = initial_state(config, x0, y0, heading0, d0, v0)
    states, covs = run_filter(time[s:], gyro[s:], meas[s:], var[s:], state, config)
    if not (np.isfinite(states).all() and np.isfinite(covs).all()):
        raise OdometryInputError(f"{log}: the filter's track is not finite; check its inputs")
    return FusedTrack(time[s:], states, covs, s)


def _fix_samples(
    table: pd.DataFrame,
    time: np.ndarray,
    start: int,
    fixes: np.ndarray | None,
    config: OdometryConfig,
    log: str,
    has_poses: bool,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The samples of the position fixes and their (M, 2) positions, or None."""
    if fixes is not None:
        fixes = np.asarray(fixes, float).reshape(-1, 3)
        check_fixes(log, fixes[:, 0], time)
        idx = np.clip(np.searchsorted(time, fixes[:, 0]), 0, len(time) - 1)
        return idx, fixes[:, 1:3]
    if config.fix_every is None or not has_poses:
        return None
    xy = table[["pose_x", "pose_y"]].to_numpy(float)
    ok = np.isfinite(xy).all(axis=1)
    ok[:start] = False
    firsts = _first_per_period(time, ok, config.fix_every, time[start], True)
    at, fixes = [], []
    for k in firsts:
        window = np.flatnonzero(ok & (time >= time[k]) & (time < time[k] + config.fix_window))
        at.append(window[len(window) // 2])
        fixes.append(np.median(xy[window], axis=0))
    return np.asarray(at, dtype=np.int64), np.asarray(fixes).reshape(-1, 2)
