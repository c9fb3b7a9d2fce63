"""Body-frame velocity labels (``vx, vy, wz``) from camera poses (``pose_x, pose_y, pose_yaw``).

World frame: x, y horizontal, yaw counter-clockwise from x. Body frame: x forward, y left, so
``vx = cos ψ ẋ + sin ψ ẏ``, ``vy = −sin ψ ẋ + cos ψ ẏ`` and ``wz = ψ̇``.

The pipeline of :func:`labels_from_poses`. A row is a camera *frame* where ``pose_x``,
``pose_y`` and ``pose_yaw`` are all finite; other rows have no frame.

1. *Segments.* Frames are split wherever two consecutive frames are more than ``max_gap``
   seconds apart; such gaps are never bridged. Segments with fewer than ``median_window``
   frames or spanning fewer than W samples (below) cannot give labels and are left out.
2. *Outliers* (a Hampel identifier). Per segment, the running median over
   ``median_window`` frames (:func:`scipy.ndimage.median_filter`) of x, y and of the unit
   yaw vector (cos ψ, sin ψ) — which needs no unwrapping, so flips near ±π cannot cause 2π
   slips — smoothed by the filter of step 3, is a reference track. It is refined twice by
   adding the smoothed running median of the residuals from it, which removes the lag of
   one frame that a running median of a moving track shows next to an outlier. A frame is
   an outlier, and dropped, if its distance from the reference exceeds
   ``outlier_threshold``·σ_pos or its wrapped yaw residual exceeds
   ``outlier_threshold``·σ_yaw, σ being 1.4826 times the median absolute residual over all
   segments (at least :data:`MIN_POSITION_SCALE` and :data:`MIN_YAW_SCALE`). Inlier yaw is
   unwrapped against the reference.
3. *Derivative.* The inliers are split into segments again by the ``max_gap`` rule; each is
   interpolated linearly onto a uniform grid with the recording's step Δ (the median time
   step) and differentiated by a quadratic Savitzky–Golay filter
   (:func:`scipy.signal.savgol_filter`) over W samples, W = round(``smoothing_window``/Δ)
   made odd by adding 1 if even (at least 3). The smoothed yaw rotates ẋ, ẏ into the body
   frame.

The NaN rule: with h = W // 2, the label at time t is defined if and only if the interval
[t − h·Δ, t + h·Δ] lies between the first and the last inlier frame of one segment of
step 3. So a gap longer than ``max_gap`` stays NaN together with h samples on either side,
shorter gaps are bridged, and so are single dropped outliers.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pandas as pd
from scipy.ndimage import median_filter
from scipy.signal import savgol_filter

from dadyn.data.schema import LABEL_COLUMNS, POSE_COLUMNS

__all__ = [
    "MIN_POSITION_SCALE",
    "MIN_YAW_SCALE",
    "CameraTrack",
    "TrackSegment",
    "camera_track",
    "labels_from_pose_table",
    "labels_from_poses",
    "track_segments",
]

MIN_POSITION_SCALE = 1e-4
"""Floor of the robust position noise scale [m], so that noise-free poses keep their frames."""
MIN_YAW_SCALE = 1e-3
"""Floor of the robust yaw noise scale [rad]."""

_POLYORDER = 2
_REFINEMENTS = 2
_MAD_TO_SIGMA = 1.4826

ArrayLike = npt.ArrayLike | pd.Series


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def _segments(times: np.ndarray, max_gap: float) -> list[np.ndarray]:
    """Index runs of ``times`` in which no step exceeds ``max_gap``."""
    if times.size == 0:
        return []
    return np.split(np.arange(times.size), np.flatnonzero(np.diff(times) > max_gap) + 1)


def _grid(first: float, last: float, step: float) -> np.ndarray:
    count = int(np.floor((last - first) / step + 1e-9)) + 1
    return first + step * np.arange(count)


def _smooth_at(
    times: np.ndarray, values: np.ndarray, at: np.ndarray, step: float, window: int
) -> np.ndarray:
    """Savitzky–Golay smoothing of ``values`` (interpolated onto a uniform grid), read at ``at``."""
    grid = _grid(times[0], times[-1], step)
    return np.interp(at, grid, savgol_filter(np.interp(grid, times, values), window, _POLYORDER))


def _running_median(values: np.ndarray, size: int) -> np.ndarray:
    return median_filter(values, size=size, mode="nearest")


def _smooth_segments(
    ft: np.ndarray,
    segments: list[np.ndarray],
    tracks: Callable[[np.ndarray], Iterable[np.ndarray]],
    step: float,
    window: int,
) -> np.ndarray:
    """Per frame: the x, y and yaw ``tracks(seg)`` of each segment, smoothed (NaN off segments)."""
    smoothed = np.full((ft.size, 3), np.nan)
    for seg in segments:
        times = ft[seg]
        for j, track in enumerate(tracks(seg)):
            smoothed[seg, j] = _smooth_at(times, track, times, step, window)
    return smoothed


def _median_reference(
    ft: np.ndarray,
    fx: np.ndarray,
    fy: np.ndarray,
    fyaw: np.ndarray,
    segments: list[np.ndarray],
    median_window: int,
    step: float,
    window: int,
) -> np.ndarray:
    """Per frame: the smoothed running median of x, y and the unit yaw vector (NaN off segments)."""

    def tracks(seg: np.ndarray) -> tuple[np.ndarray, ...]:
        sin = _running_median(np.sin(fyaw[seg]), median_window)
        cos = _running_median(np.cos(fyaw[seg]), median_window)
        return (
            _running_median(fx[seg], median_window),
            _running_median(fy[seg], median_window),
            np.unwrap(np.arctan2(sin, cos)),
        )

    return _smooth_segments(ft, segments, tracks, step, window)


def _refine_reference(
    ft: np.ndarray,
    fx: np.ndarray,
    fy: np.ndarray,
    fyaw: np.ndarray,
    reference: np.ndarray,
    segments: list[np.ndarray],
    median_window: int,
    step: float,
    window: int,
) -> np.ndarray:
    """The reference plus the smoothed running median of the residuals from it."""
    residuals = (
        fx - reference[:, 0],
        fy - reference[:, 1],
        _wrap(fyaw - reference[:, 2]),
    )

    def tracks(seg: np.ndarray) -> Iterator[np.ndarray]:
        for j, residual in enumerate(residuals):
            yield reference[seg, j] + _running_median(residual[seg], median_window)

    return _smooth_segments(ft, segments, tracks, step, window)


def _inliers(
    fx: np.ndarray,
    fy: np.ndarray,
    fyaw: np.ndarray,
    reference: np.ndarray,
    threshold: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Frames within ``threshold`` robust σ of the reference, and yaw unwrapped against it."""
    ok = np.isfinite(reference[:, 0])
    rx, ry = fx - reference[:, 0], fy - reference[:, 1]
    ryaw = _wrap(fyaw - reference[:, 2])
    pos_scale = max(
        MIN_POSITION_SCALE, _MAD_TO_SIGMA * float(np.median(np.abs(np.r_[rx[ok], ry[ok]])))
    )
    yaw_scale = max(MIN_YAW_SCALE, _MAD_TO_SIGMA * float(np.median(np.abs(ryaw[ok]))))
    with np.errstate(invalid="ignore"):
        inlier = (
            ok
            & (np.hypot(rx, ry) <= threshold * pos_scale)
            & (np.abs(ryaw) <= threshold * yaw_scale)
        )
    return inlier, reference[:, 2] + ryaw


def _check_inputs(
    arrays: Sequence[np.ndarray],
    median_window: int,
    smoothing_window: float,
    max_gap: float,
    outlier_threshold: float,
) -> None:
    if any(a.ndim != 1 for a in arrays):
        shapes = ", ".join(str(a.shape) for a in arrays)
        raise ValueError(f"time, pose_x, pose_y and pose_yaw must be 1-D, got shapes {shapes}")
    lengths = [a.size for a in arrays]
    if len(set(lengths)) > 1:
        listed = ", ".join(str(n) for n in lengths[:-1]) + f" and {lengths[-1]}"
        raise ValueError(
            f"time, pose_x, pose_y and pose_yaw must have the same length, got {listed}"
        )
    if not (isinstance(median_window, int | np.integer) and median_window >= 1):
        raise ValueError(f"median_window must be an odd number of frames ≥ 1, got {median_window}")
    if median_window % 2 == 0:
        raise ValueError(f"median_window must be an odd number of frames ≥ 1, got {median_window}")
    for name, value in (
        ("smoothing_window", smoothing_window),
        ("max_gap", max_gap),
        ("outlier_threshold", outlier_threshold),
    ):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be positive, got {value}")
    time = arrays[0]
    if time.size < 2:
        raise ValueError(f"labels need at least 2 samples, got {time.size}")
    bad = np.flatnonzero(~np.isfinite(time))
    if bad.size:
        raise ValueError(f"time must be finite (row {bad[0]} is {float(time[bad[0]])!r})")
    back = np.flatnonzero(~(np.diff(time) > 0))
    if back.size:
        row = int(back[0]) + 1
        raise ValueError(
            f"time must increase strictly (row {row}: {float(time[row])!r} after "
            f"{float(time[row - 1])!r})"
        )


def labels_from_poses(
    time: ArrayLike,
    pose_x: ArrayLike,
    pose_y: ArrayLike,
    pose_yaw: ArrayLike,
    *,
    median_window: int = 7,
    smoothing_window: float = 0.5,
    max_gap: float = 0.25,
    outlier_threshold: float = 5.0,
) -> pd.DataFrame:
    """Body-frame velocity labels from camera poses on a recording's sample grid.

    A row is a camera *frame* where ``pose_x``, ``pose_y`` and ``pose_yaw`` are all finite;
    other rows have no frame. Segments, outliers, derivative and the NaN rule: see the module
    docstring.

    Parameters
    ----------
    time
        Sample times [s], finite and strictly increasing (a fixed sample rate is assumed).
    pose_x, pose_y
        Camera position in the world frame [m], NaN where there is no frame.
    pose_yaw
        Camera yaw, counter-clockwise [rad], wrapped or not, NaN where there is no frame.
    median_window
        Median filter length in frames (odd).
    smoothing_window
        Savitzky–Golay window [s].
    max_gap
        Longest time between two frames that is bridged [s].
    outlier_threshold
        Outlier threshold in robust standard deviations.

    Returns
    -------
    pandas.DataFrame
        Columns ``vx, vy`` [m/s] and ``wz`` [rad/s], one row per sample (the index of ``time``
        if it is a Series).

    Raises
    ------
    ValueError
        Mismatched lengths, bad time stamps, invalid parameters, or no camera frame at all.
    """
    index = time.index if isinstance(time, pd.Series) else None
    t, x, y, yaw = (
        a.to_numpy(dtype=np.float64, na_value=np.nan)
        if isinstance(a, pd.Series)
        else np.asarray(a, dtype=np.float64)
        for a in (time, pose_x, pose_y, pose_yaw)
    )
    _check_inputs((t, x, y, yaw), median_window, smoothing_window, max_gap, outlier_threshold)
    track = camera_track(
        t,
        x,
        y,
        yaw,
        median_window=median_window,
        smoothing_window=smoothing_window,
        max_gap=max_gap,
        outlier_threshold=outlier_threshold,
    )
    out = np.full((t.size, 3), np.nan)
    for seg in track_segments(t, track, max_gap):
        dyaw = savgol_filter(seg.yaw, track.window, _POLYORDER, deriv=1, delta=track.step)
        psi = savgol_filter(seg.yaw, track.window, _POLYORDER)
        cos, sin = np.cos(psi), np.sin(psi)
        seg.write(t, (cos * seg.dx + sin * seg.dy, -sin * seg.dx + cos * seg.dy, dyaw), out)
    return pd.DataFrame(out, columns=list(LABEL_COLUMNS), index=index)


@dataclass(frozen=True)
class CameraTrack:
    """The inlier camera frames of a recording (steps 1 and 2 of :func:`labels_from_poses`).

    Attributes
    ----------
    rows
        Sample rows of the inlier frames.
    time, x, y
        Their times [s] and world positions [m].
    yaw
        Their yaw [rad], unwrapped against the reference track.
    step
        The recording's time step Δ [s] (the median step).
    window
        The Savitzky–Golay window W [samples] (odd, at least 3).
    """

    rows: np.ndarray
    time: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    step: float
    window: int


@dataclass(frozen=True)
class TrackSegment:
    """One gap-free run of inlier frames on a uniform grid, differentiated (step 3)."""

    grid: np.ndarray
    """Uniform times [s] from the segment's first to its last frame, step Δ."""
    dx: np.ndarray
    dy: np.ndarray
    """World-frame velocity [m/s] on ``grid`` (Savitzky–Golay derivative)."""
    yaw: np.ndarray
    """Unwrapped camera yaw [rad] interpolated onto ``grid``."""
    half: int
    """W // 2: samples at either end of ``grid`` without a full window."""
    step: float
    """Δ [s]."""

    def write(
        self, t: np.ndarray, columns: Sequence[np.ndarray], out: np.ndarray, first: int = 0
    ) -> None:
        """Write ``columns`` (each on ``grid``) into ``out[:, first:]`` at the rows of ``t``
        that the NaN rule defines (the grid less ``half`` samples at either end)."""
        inner = slice(self.half, self.grid.size - self.half)
        tolerance = 1e-6 * self.step
        rows = (t >= self.grid[inner][0] - tolerance) & (t <= self.grid[inner][-1] + tolerance)
        for j, values in enumerate(columns):
            out[rows, first + j] = np.interp(t[rows], self.grid[inner], values[inner])


def camera_track(
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    *,
    median_window: int,
    smoothing_window: float,
    max_gap: float,
    outlier_threshold: float,
) -> CameraTrack:
    """Steps 1 and 2 of :func:`labels_from_poses` on checked float arrays: the inlier frames.

    Raises
    ------
    ValueError
        No camera frame at all.
    """
    frames = np.flatnonzero(np.isfinite(x) & np.isfinite(y) & np.isfinite(yaw))
    if frames.size == 0:
        raise ValueError("no camera frames: pose_x, pose_y and pose_yaw are never all finite")
    step = float(np.median(np.diff(t)))
    window = max(3, round(smoothing_window / step) | 1)
    ft, fx, fy, fyaw = t[frames], x[frames], y[frames], yaw[frames]
    segments = [
        seg
        for seg in _segments(ft, max_gap)
        if seg.size >= median_window and _grid(ft[seg][0], ft[seg][-1], step).size >= window
    ]
    if not segments:
        empty = np.empty(0)
        return CameraTrack(frames[:0], empty, empty, empty, empty, step, window)
    reference = _median_reference(ft, fx, fy, fyaw, segments, median_window, step, window)
    for _ in range(_REFINEMENTS):
        reference = _refine_reference(
            ft, fx, fy, fyaw, reference, segments, median_window, step, window
        )
    inlier, unwrapped = _inliers(fx, fy, fyaw, reference, outlier_threshold)
    return CameraTrack(
        frames[inlier], ft[inlier], fx[inlier], fy[inlier], unwrapped[inlier], step, window
    )


def track_segments(t: np.ndarray, track: CameraTrack, max_gap: float) -> Iterator[TrackSegment]:
    """Step 3 of :func:`labels_from_poses` up to the rotation: per gap-free run of inlier frames
    (split by the ``max_gap`` rule) that spans at least W samples, the world-frame velocity."""
    step, window = track.step, track.window
    for seg in _segments(track.time, max_gap):
        times = track.time[seg]
        grid = _grid(times[0], times[-1], step)
        if grid.size < window:
            continue
        gx = np.interp(grid, times, track.x[seg])
        gy = np.interp(grid, times, track.y[seg])
        gyaw = np.interp(grid, times, np.unwrap(track.yaw[seg]))
        dx = savgol_filter(gx, window, _POLYORDER, deriv=1, delta=step)
        dy = savgol_filter(gy, window, _POLYORDER, deriv=1, delta=step)
        yield TrackSegment(grid, dx, dy, gyaw, window // 2, step)


def labels_from_pose_table(
    table: pd.DataFrame,
    *,
    overwrite: bool = False,
    median_window: int = 7,
    smoothing_window: float = 0.5,
    max_gap: float = 0.25,
    outlier_threshold: float = 5.0,
) -> pd.DataFrame:
    """A copy of a canonical table with ``vx, vy, wz`` computed by :func:`labels_from_poses`.

    Parameters
    ----------
    table
        A table with ``time, pose_x, pose_y, pose_yaw``.
    overwrite
        Replace label columns that already hold values; without it such a table is an error.
    median_window, smoothing_window, max_gap, outlier_threshold
        As for :func:`labels_from_poses`.

    Returns
    -------
    pandas.DataFrame
        The copy, with the label columns set (appended at the end if they were absent).

    Raises
    ------
    ValueError
        A pose column is missing, or labels exist and ``overwrite`` is false.
    """
    needed = ("time", *POSE_COLUMNS)
    missing = [c for c in needed if c not in table.columns]
    if missing:
        listed = ", ".join(repr(c) for c in missing)
        raise ValueError(
            f"labels need columns time, pose_x, pose_y and pose_yaw; the table lacks {listed}"
        )
    if not overwrite:
        held = {
            c: int(table[c].notna().sum())
            for c in LABEL_COLUMNS
            if c in table.columns and table[c].notna().any()
        }
        if held:
            listed = ", ".join(f"{c}: {n} values" for c, n in held.items())
            raise ValueError(
                f"the table already has labels ({listed}); pass overwrite=True to replace them"
            )
    labels = labels_from_poses(
        table["time"].to_numpy(dtype=np.float64),
        table["pose_x"].to_numpy(dtype=np.float64, na_value=np.nan),
        table["pose_y"].to_numpy(dtype=np.float64, na_value=np.nan),
        table["pose_yaw"].to_numpy(dtype=np.float64, na_value=np.nan),
        median_window=median_window,
        smoothing_window=smoothing_window,
        max_gap=max_gap,
        outlier_threshold=outlier_threshold,
    )
    result = table.copy()
    for column in LABEL_COLUMNS:
        result[column] = labels[column].to_numpy()
    return result
