"""Dead reckoning: estimated body velocity and IMU heading integrated into a planar track.

The track starts at the first camera pose where an estimate exists (made there or held from
an earlier sample), with the IMU heading turned to the camera's heading there; each step
rotates (vx, vy) by the heading and integrates it over the sample interval (forward Euler),
holding the last estimate through samples without one. Estimates made at some samples only
(the run's predictions, at its window ends) go through the same rule (:func:`on_samples`):
each is held until the next.
Errors are the distances to the camera track wherever it has a pose, as a percentage of the
distance travelled: the length of the camera track sampled once per ``path_step`` seconds
(sampling every frame would add the camera's noise to the length).
:func:`fuse` scores the fused-odometry filter's track (:mod:`dadyn.odometry`) the same way,
with its NEES against the camera.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from dadyn.atomic import atomic_path
from dadyn.data.schema import POSE_COLUMNS
from dadyn.odometry import (
    FusedTrack,
    OdometryConfig,
    fraction_in_band,
    fuse_table,
    position_nees,
)


@dataclass(frozen=True)
class Track:
    """An estimated track against the camera's, and its relative position errors."""

    time: np.ndarray
    estimate: np.ndarray
    """(N, 2) dead-reckoned x, y [m], from the start sample on."""
    camera: np.ndarray
    """(N, 2) camera x, y [m], NaN where no pose."""
    distance: float
    """Distance travelled [m] along the camera track."""
    final_error_pct: float
    mean_error_pct: float


def has_poses(table: pd.DataFrame) -> bool:
    """Whether ``table`` holds camera poses and the IMU heading to dead-reckon against."""
    cols = [*POSE_COLUMNS, "yaw"]
    return all(c in table.columns for c in cols) and bool(
        np.isfinite(table[list(POSE_COLUMNS)].to_numpy(float)).all(axis=1).any()
    )


def _path_length(time: np.ndarray, xy: np.ndarray, step: float) -> float:
    ok = np.isfinite(xy).all(axis=1)
    t, p = time[ok], xy[ok]
    if len(t) < 2:
        return 0.0
    bins = np.floor((t - t[0]) / step)
    first = np.concatenate([[True], bins[1:] != bins[:-1]])
    keep = p[first]
    if not first[-1]:
        keep = np.vstack([keep, p[-1]])
    return float(np.linalg.norm(np.diff(keep, axis=0), axis=1).sum())


def on_samples(time: np.ndarray, at: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """``velocity`` ((M, 3) at the time stamps ``at``, each one of ``time``'s samples) as
    :func:`dead_reckon` takes it: (N, 3) per sample of ``time``, NaN at the other samples.

    Raises
    ------
    ValueError
        A time stamp of ``at`` is not one of ``time``'s, or the lengths of ``at`` and
        ``velocity`` differ.
    """
    if len(at) != len(velocity):
        raise ValueError(f"{len(at)} time stamps for {len(velocity)} estimates")
    idx = np.clip(np.searchsorted(time, at), 0, max(len(time) - 1, 0))
    off = np.flatnonzero(time[idx] != at) if len(time) else np.arange(len(at))
    if len(off):
        raise ValueError(f"time stamp {at[off[0]]:g} s is not a sample of the recording")
    out = np.full((len(time), velocity.shape[1]), np.nan)
    out[idx] = velocity
    return out


def dead_reckon(table: pd.DataFrame, velocity: np.ndarray, *, path_step: float = 1.0) -> Track:
    """Integrate ``velocity`` ((N, 3) per sample of ``table``, NaN where no estimate: the last
    estimate is held there) with the table's ``yaw`` into a track aligned with the camera at
    the start, the first sample with a pose and an estimate made or held.

    Raises
    ------
    ValueError
        No sample has both an estimate and a camera pose.
    """
    time = table["time"].to_numpy(float)
    pose = table[list(POSE_COLUMNS)].to_numpy(float)
    held = pd.DataFrame(velocity).ffill().to_numpy()
    start_ok = np.flatnonzero(np.isfinite(held).all(axis=1) & np.isfinite(pose).all(axis=1))
    if not len(start_ok):
        raise ValueError("no sample has both an estimate and a camera pose to start from")
    s = start_ok[0]
    v = held[s:, :2]
    yaw = table["yaw"].to_numpy(float)[s:]
    heading = yaw + (pose[s, 2] - yaw[0])
    cos, sin = np.cos(heading), np.sin(heading)
    world = np.stack([v[:, 0] * cos - v[:, 1] * sin, v[:, 0] * sin + v[:, 1] * cos], axis=1)
    t = time[s:]
    steps = world[:-1] * np.diff(t)[:, None]
    est = pose[s, :2] + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])
    return against_camera(t, est, pose[s:, :2], path_step)


def against_camera(
    time: np.ndarray, estimate: np.ndarray, camera: np.ndarray, path_step: float = 1.0
) -> Track:
    """The :class:`Track` of ``estimate`` ((N, 2) x, y) against ``camera`` ((N, 2), NaN where
    no pose) at the same samples ``time``."""
    seen = np.isfinite(camera).all(axis=1)
    err = np.linalg.norm(estimate[seen] - camera[seen], axis=1)
    dist = _path_length(time, camera, path_step)
    scale = 100.0 / dist if dist > 0 else float("nan")
    return Track(time, estimate, camera, dist, float(err[-1] * scale), float(err.mean() * scale))


@dataclass(frozen=True)
class FusedResult:
    """The fused-odometry filter's track against the camera's, and its consistency."""

    track: Track
    fused: FusedTrack
    nees_in_band: float
    """The fraction of the samples with a pose whose position NEES (against the camera, its
    noise ``config.fix_std`` added) lies in the χ²₂ 95 % band."""


def fuse(
    table: pd.DataFrame,
    velocity: np.ndarray | None,
    config: OdometryConfig,
    *,
    variance: np.ndarray | None = None,
    log: str = "log",
    path_step: float = 1.0,
) -> FusedResult:
    """The filter (:func:`dadyn.odometry.fuse_table`) over ``table`` with ``velocity`` ((N, ≥2)
    per sample, NaN where no estimate; None: the gyro alone) and its ``variance``, scored as
    :func:`dead_reckon` scores the integration.

    Raises
    ------
    dadyn.odometry.OdometryInputError
        Bad input, or no sample to start from.
    """
    fused = fuse_table(table, velocity, config, variance=variance, log=log)
    camera = table[["pose_x", "pose_y"]].to_numpy(float)[fused.start :]
    nees = position_nees(fused, camera, config.fix_std)
    track = against_camera(fused.time, fused.xy, camera, path_step)
    return FusedResult(track, fused, fraction_in_band(nees))


def fused_output(fused: FusedTrack, time: np.ndarray, velocity: np.ndarray) -> pd.DataFrame:
    """The fused track (``time, x, y, depth, heading``, their variances) beside the velocity
    estimates ((N, ≥3) ``vx, vy, wz`` at the samples ``time``; NaN where none) it fused."""
    out = fused.table()
    at = np.searchsorted(time, out["time"].to_numpy())
    for j, c in enumerate(("vx", "vy", "wz")):
        out.insert(1 + j, c, velocity[at, j])
    return out


def write_fused(table: pd.DataFrame, out: Path | str, *, force: bool = False) -> Path:
    """Write :func:`fused_output`'s table as CSV or Parquet (by the suffix), atomically."""
    out = Path(out)
    with atomic_path(out, force=force) as tmp:
        if out.suffix == ".parquet":
            table.to_parquet(tmp, index=False)
        else:
            table.to_csv(tmp, index=False)
    return out


def robot_config(robot: str, **overrides: object) -> OdometryConfig:
    """The filter's figures from ``robot``'s descriptor (a plugin name or a robot folder), the
    defaults where it cannot be resolved."""
    from dadyn.errors import DadynError
    from dadyn.folder_robot import resolve_robot
    from dadyn.odometry import from_descriptor
    from dadyn.registry import PluginError

    try:
        return from_descriptor(resolve_robot(robot).descriptor(), **overrides)
    except (PluginError, DadynError, ValueError):
        return OdometryConfig.model_validate(overrides)


def fuse_estimates(
    table: pd.DataFrame,
    velocity: np.ndarray,
    columns: list[str],
    robot: str,
    *,
    log: str,
    out: Path | str,
    force: bool = False,
) -> tuple[Path, FusedResult | None, FusedTrack]:
    """``dadyn estimate --fuse``: the log's per-sample ``velocity`` (the model's output
    ``columns``; ``std_vx``, ``std_vy`` become the variance) through the filter with
    ``robot``'s figures, written to ``out`` (:func:`fused_output`). The scored result (None
    without camera poses) and the fused track."""
    config = robot_config(robot)
    var = None
    if {"std_vx", "std_vy"} <= set(columns):
        std = velocity[:, [columns.index("std_vx"), columns.index("std_vy")]].astype(float)
        var = np.where(np.isfinite(velocity[:, :2]).all(axis=1)[:, None], std**2, np.nan)
    scored = None
    if has_poses(table):
        scored = fuse(table, velocity, config, variance=var, log=log)
        fused = scored.fused
    else:
        fused = fuse_table(table, velocity, config, variance=var, log=log)
    time = table["time"].to_numpy(float)
    path = write_fused(fused_output(fused, time, velocity.astype(float)), out, force=force)
    return path, scored, fused
