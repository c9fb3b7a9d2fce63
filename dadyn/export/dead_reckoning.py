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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from dadyn.data.schema import POSE_COLUMNS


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
    cam = pose[s:, :2]
    seen = np.isfinite(cam).all(axis=1)
    err = np.linalg.norm(est[seen] - cam[seen], axis=1)
    dist = _path_length(t, cam, path_step)
    scale = 100.0 / dist if dist > 0 else float("nan")
    return Track(t, est, cam, dist, float(err[-1] * scale), float(err.mean() * scale))
