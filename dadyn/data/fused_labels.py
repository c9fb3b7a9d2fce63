"""Fused velocity labels: the camera for position and the slow heading, the IMU for the rest.

The pose labels (:mod:`dadyn.data.labels`) take everything from the camera, through a
Savitzky–Golay smoother of W samples: the yaw rate is a smoothed camera yaw rate, and the
body-frame velocity misses the fin-frequency motion that the smoother removes. The *fused*
pipeline of :func:`fused_labels` keeps the camera for what it measures well (position and,
over tens of seconds, heading) and takes the rest from the IMU. Notation: φ, θ the roll and
pitch estimates, g_y, g_z the gyro, a_x, a_y the heading-frame acceleration with gravity
removed (the canonical ``acc_x, acc_y``), Δ the time step.

1. *Camera track.* Steps 1 and 2 of the pose pipeline (segments by ``max_gap``, the Hampel
   identifier against ``outlier_threshold``): inlier frames k at times t_k with position
   (x_k, y_k) and yaw ψ_k (:func:`~dadyn.data.labels.camera_track`).
2. *Heading rate from the gyro.* The Euler yaw rate, which the labels estimate (a body turning
   about its own z axis while pitched turns its heading by less):
   ω = (g_y sin φ + g_z cos φ) / cos θ, and its integral Θ(t) = ∫₀ᵗ ω dt (trapezoids).
3. *Bias against the camera yaw.* At each inlier frame d_k = ψ_k − Θ(t_k), wrapped and then
   unwrapped along k (d varies slowly, so a wrap is never mistaken for a turn). Since
   Θ = ψ − ψ(0) + ∫ b dt with b the gyro bias, d = ψ(0) − ∫ b dt + camera noise. A local linear
   fit of d with a tricube kernel K over ``bias_window`` seconds centred on each row t,
   min over (α, β) of Σ_k K(t_k − t) (d_k − α − β (t_k − t))², gives the offset α(t) and the
   slope β(t) = −b̂(t). Fused heading ψ_f = Θ + α; fused yaw rate ``wz`` = ω + β.
4. *World velocity.* Step 3 of the pose pipeline up to the rotation: per gap-free run of inlier
   frames, v_c = D(x, y), D being the quadratic Savitzky–Golay derivative over W samples.
   With ``accelerometer``, the band above the smoother's cutoff comes from the accelerometer
   instead: a_w = R(ψ_f) (a_x, a_y), u = ∫ a_w dt and U = ∫ u dt over the run, and
   v_w = v_c + u − D(U). The camera gives D applied to the true track (plus noise) and U is
   the true track up to the accelerometer's errors, so the two parts add up to the whole
   velocity: D's band from the camera, the rest from the accelerometer. A constant
   accelerometer bias integrates to a quadratic in U, whose derivative D gives exactly, so it
   cancels in u − D(U); slower errors are attenuated as D attenuates the camera's fast motion.
5. *Body frame.* ``vx = cos ψ_f v_wx + sin ψ_f v_wy``, ``vy = −sin ψ_f v_wx + cos ψ_f v_wy``,
   with the fused heading at every sample (not a smoothed camera yaw).

The NaN rule is the pose pipeline's: a row has labels (all three) exactly where
:func:`~dadyn.data.labels.labels_from_poses` gives them for the same poses and parameters, so
the two modes label the same rows.

The labels then share information with the model's inputs (``wz`` is essentially ``gyro_z``,
and the fast part of ``vx, vy`` is integrated ``acc_x, acc_y``): they are closer to the true
velocity, at the price of a yardstick that is no longer independent of the IMU.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.integrate import cumulative_trapezoid
from scipy.ndimage import correlate1d
from scipy.signal import savgol_filter

from dadyn.data.label_mode import LABEL_MODES, LabelMode
from dadyn.data.labels import (
    ArrayLike,
    CameraTrack,
    _check_inputs,
    _wrap,
    camera_track,
    labels_from_poses,
    track_segments,
)
from dadyn.data.schema import LABEL_COLUMNS, POSE_COLUMNS

__all__ = [
    "FUSED_INPUTS",
    "LABEL_MODES",
    "LabelMode",
    "fused_labels",
    "labels_from_table",
]

FUSED_INPUTS: tuple[str, ...] = ("gyro_y", "gyro_z", "roll", "pitch", "acc_x", "acc_y")
"""The sensor columns that :func:`fused_labels` reads besides time and poses."""

_POLYORDER = 2


def _as_float(a: ArrayLike) -> np.ndarray:
    if isinstance(a, pd.Series):
        return a.to_numpy(dtype=np.float64, na_value=np.nan)
    return np.asarray(a, dtype=np.float64)


def _check_sensors(n: int, sensors: dict[str, np.ndarray], bias_window: float) -> None:
    for name, values in sensors.items():
        if values.ndim != 1 or values.size != n:
            raise ValueError(f"{name} must be 1-D with {n} samples like time, got {values.shape}")
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(
                f"{name} must be finite on every row for fused labels (row {bad[0]} is "
                f"{float(values[bad[0]])!r}); fill it, or use the pose labels"
            )
    if not (np.isfinite(bias_window) and bias_window > 0):
        raise ValueError(f"bias_window must be positive, got {bias_window}")


def _tricube(half: int) -> np.ndarray:
    u = np.arange(-half, half + 1) / (half + 1)
    return (1.0 - np.abs(u) ** 3) ** 3


def _local_linear(
    n: int, rows: np.ndarray, values: np.ndarray, half: int, step: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per sample row j: the tricube-weighted least-squares line through ``values`` at
    ``rows`` within ``half`` rows of j; its value α and slope β [per s] at j (NaN where
    fewer than two frames are in reach)."""
    offsets = np.arange(-half, half + 1) * step
    kernel = _tricube(half)
    weight = np.zeros(n)
    weight[rows] = 1.0
    data = np.zeros(n)
    data[rows] = values

    def moment(signal: np.ndarray, power: int) -> np.ndarray:
        return correlate1d(signal, kernel * offsets**power, mode="constant", cval=0.0)

    s0, s1, s2 = (moment(weight, p) for p in (0, 1, 2))
    t0, t1 = moment(data, 0), moment(data, 1)
    det = s0 * s2 - s1 * s1
    with np.errstate(invalid="ignore", divide="ignore"):
        ok = det > 1e-12 * np.maximum(s0 * s2, 1e-300)
        alpha = np.where(ok, (s2 * t0 - s1 * t1) / det, np.nan)
        beta = np.where(ok, (s0 * t1 - s1 * t0) / det, np.nan)
    return alpha, beta


def _fast_part(accel: np.ndarray, grid: np.ndarray, window: int, step: float) -> np.ndarray:
    """u − D(U): the integrated acceleration u less the Savitzky–Golay derivative D of its
    integral U, the band of the velocity that D removes from the camera's positions."""
    u = cumulative_trapezoid(accel, grid, initial=0.0)
    position = cumulative_trapezoid(u, grid, initial=0.0)
    return u - savgol_filter(position, window, _POLYORDER, deriv=1, delta=step)


def fused_labels(
    time: ArrayLike,
    pose_x: ArrayLike,
    pose_y: ArrayLike,
    pose_yaw: ArrayLike,
    gyro_y: ArrayLike,
    gyro_z: ArrayLike,
    roll: ArrayLike,
    pitch: ArrayLike,
    acc_x: ArrayLike,
    acc_y: ArrayLike,
    *,
    median_window: int = 7,
    smoothing_window: float = 0.5,
    max_gap: float = 0.25,
    outlier_threshold: float = 5.0,
    bias_window: float = 30.0,
    accelerometer: bool = True,
) -> pd.DataFrame:
    """Body-frame velocity labels from camera poses fused with the gyro and accelerometer.

    The pipeline and its equations: see the module docstring.

    Parameters
    ----------
    time, pose_x, pose_y, pose_yaw
        As for :func:`~dadyn.data.labels.labels_from_poses`.
    gyro_y, gyro_z
        Body angular rates [rad/s], finite on every row.
    roll, pitch
        Attitude estimates [rad], finite on every row.
    acc_x, acc_y
        Heading-frame acceleration, gravity removed [m/s²], finite on every row (read only
        with ``accelerometer``).
    median_window, smoothing_window, max_gap, outlier_threshold
        The pose pipeline's, as for :func:`~dadyn.data.labels.labels_from_poses`.
    bias_window
        Width of the local linear fit of the gyro heading's offset to the camera yaw [s]:
        long enough to average the camera's yaw noise, short against the bias's drift.
    accelerometer
        Take the velocity above the smoother's cutoff from the accelerometer (step 4);
        without it, the camera's derivative alone, rotated with the fused heading.

    Returns
    -------
    pandas.DataFrame
        Columns ``vx, vy`` [m/s] and ``wz`` [rad/s], one row per sample, NaN on the rows that
        the pose labels leave NaN.

    Raises
    ------
    ValueError
        Mismatched lengths, bad time stamps, non-finite sensor values, invalid parameters, or
        no camera frame at all.
    """
    index = time.index if isinstance(time, pd.Series) else None
    t, x, y, yaw = (_as_float(a) for a in (time, pose_x, pose_y, pose_yaw))
    _check_inputs((t, x, y, yaw), median_window, smoothing_window, max_gap, outlier_threshold)
    named = {"gyro_y": gyro_y, "gyro_z": gyro_z, "roll": roll, "pitch": pitch}
    if accelerometer:
        named |= {"acc_x": acc_x, "acc_y": acc_y}
    sensors = {k: _as_float(v) for k, v in named.items()}
    _check_sensors(t.size, sensors, bias_window)
    track = camera_track(t, x, y, yaw, median_window=median_window,
                         smoothing_window=smoothing_window, max_gap=max_gap,
                         outlier_threshold=outlier_threshold)  # fmt: skip
    out = np.full((t.size, 3), np.nan)
    if track.rows.size == 0:
        return pd.DataFrame(out, columns=list(LABEL_COLUMNS), index=index)

    heading, wz = _fused_heading(t, sensors, track, bias_window)
    _body_velocity(t, heading, sensors, track, max_gap, accelerometer, out)
    labelled = np.isfinite(out[:, 0])
    out[labelled, 2] = wz[labelled]
    out[~np.isfinite(out[:, 2]), :] = np.nan
    return pd.DataFrame(out, columns=list(LABEL_COLUMNS), index=index)


def _fused_heading(
    t: np.ndarray, sensors: dict[str, np.ndarray], track: CameraTrack, bias_window: float
) -> tuple[np.ndarray, np.ndarray]:
    """Steps 1–2: the gyro's heading rate, its integral pulled onto the camera yaw by a local
    linear fit over ``bias_window``; the fused heading and yaw rate per sample."""
    phi, theta = sensors["roll"], sensors["pitch"]
    rate = (sensors["gyro_y"] * np.sin(phi) + sensors["gyro_z"] * np.cos(phi)) / np.cos(theta)
    heading_gyro = cumulative_trapezoid(rate, t, initial=0.0)
    offset = np.unwrap(_wrap(track.yaw - heading_gyro[track.rows]))
    centre = float(np.median(offset))
    half = max(1, round(0.5 * bias_window / track.step))
    alpha, beta = _local_linear(t.size, track.rows, offset - centre, half, track.step)
    return heading_gyro + centre + alpha, rate + beta


def _body_velocity(
    t: np.ndarray,
    heading: np.ndarray,
    sensors: dict[str, np.ndarray],
    track: CameraTrack,
    max_gap: float,
    accelerometer: bool,
    out: np.ndarray,
) -> None:
    """Steps 3–4: each segment's camera velocity (plus the accelerometer's fast part),
    rotated into the body frame with the fused heading, written into ``out``'s vx, vy."""
    for seg in track_segments(t, track, max_gap):
        psi = np.interp(seg.grid, t, heading)
        cos, sin = np.cos(psi), np.sin(psi)
        vwx, vwy = seg.dx, seg.dy
        if accelerometer:
            ax = np.interp(seg.grid, t, sensors["acc_x"])
            ay = np.interp(seg.grid, t, sensors["acc_y"])
            vwx = vwx + _fast_part(cos * ax - sin * ay, seg.grid, track.window, track.step)
            vwy = vwy + _fast_part(sin * ax + cos * ay, seg.grid, track.window, track.step)
        seg.write(t, (cos * vwx + sin * vwy, -sin * vwx + cos * vwy), out)


def labels_from_table(
    table: pd.DataFrame,
    mode: LabelMode = "poses",
    *,
    median_window: int = 7,
    smoothing_window: float = 0.5,
    max_gap: float = 0.25,
    outlier_threshold: float = 5.0,
    bias_window: float = 30.0,
    accelerometer: bool = True,
) -> pd.DataFrame:
    """The labels of a canonical table's poses (and, for ``fused``, its IMU columns).

    Parameters
    ----------
    table
        A table with ``time, pose_x, pose_y, pose_yaw`` and, for ``fused``,
        :data:`FUSED_INPUTS`.
    mode
        ``poses`` (:func:`~dadyn.data.labels.labels_from_poses`) or ``fused``
        (:func:`fused_labels`).
    median_window, smoothing_window, max_gap, outlier_threshold
        The pose pipeline's parameters (both modes).
    bias_window, accelerometer
        The fused pipeline's (ignored for ``poses``).

    Returns
    -------
    pandas.DataFrame
        ``vx, vy, wz`` on the table's index.

    Raises
    ------
    ValueError
        An unknown mode, a missing column, or what the pipeline raises.
    """
    if mode not in LABEL_MODES:
        raise ValueError(f"labels must be one of {', '.join(LABEL_MODES)}, got {mode!r}")
    needed = ("time", *POSE_COLUMNS, *(FUSED_INPUTS if mode == "fused" else ()))
    missing = [c for c in needed if c not in table.columns]
    if missing:
        raise ValueError(
            f"{mode} labels need columns {', '.join(needed)}; the table lacks {', '.join(missing)}"
        )
    pose = dict(
        median_window=median_window,
        smoothing_window=smoothing_window,
        max_gap=max_gap,
        outlier_threshold=outlier_threshold,
    )
    columns = [table[c] for c in ("time", *POSE_COLUMNS)]
    if mode == "poses":
        return labels_from_poses(*columns, **pose)  # type: ignore[arg-type]
    return fused_labels(
        *columns,
        *(table[c] for c in FUSED_INPUTS),
        **pose,  # type: ignore[arg-type]
        bias_window=bias_window,
        accelerometer=accelerometer,
    )
