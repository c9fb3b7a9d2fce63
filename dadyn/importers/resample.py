"""Resampling onto the recording's fixed-rate grid, with every sample accounted for.

- *continuous* signals (sensors): linear interpolation (:func:`numpy.interp`), after a
  zero-phase low-pass (:func:`scipy.signal.sosfiltfilt`) where the source is sampled faster
  than 1.5× the output rate, so that downsampling does not alias;
- *labels*: linear interpolation between two finite samples no farther apart than the label
  gap, NaN elsewhere;
- *commands* (fin amplitudes, offsets, frequencies): zero-order hold, the latest command at or
  before each row;
- *frames* (camera poses): each frame on the row nearest its time, as the simulator does
  (:func:`dadyn.sim.sensors.camera_rows`); rows without a frame stay NaN, never bridged.

Each function returns the values and a :class:`Counts` of the output rows: ``exact`` (a source
sample at the row's time, or a placed frame), ``interpolated`` (from the neighbouring samples,
or held), ``filled`` (bridging missing source samples: NaN rows, or for continuous signals a
step over 1.5 median source steps), ``nan``
(left NaN); ``dropped`` counts source samples that reach no row (outside the output span, or
a second frame on one row).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, sosfiltfilt

__all__ = [
    "GAP_STEPS",
    "Counts",
    "Gap",
    "hold",
    "linear",
    "make_grid",
    "place_frames",
]

GAP_STEPS = 1.5
"""A step over this many median source steps is a gap: the rows in it are counted as filled."""
_CUTOFF = 0.4
"""Anti-alias cut-off, as a fraction of the output rate (0.5 is Nyquist)."""
_ORDER = 4


@dataclass
class Counts:
    """How the output rows of one column were made (see the module docstring)."""

    exact: int = 0
    interpolated: int = 0
    filled: int = 0
    nan: int = 0
    dropped: int = 0


@dataclass(frozen=True)
class Gap:
    """Consecutive finite samples ``a`` and ``b`` (indices into the source) too far apart."""

    a: int
    b: int
    seconds: float


def make_grid(start: float, end: float, rate: float) -> np.ndarray:
    """``start + k / rate`` for every k that stays within ``end`` (1 ppb slack)."""
    count = int(np.floor((end - start) * rate + 1e-9)) + 1
    return start + np.arange(max(count, 0)) / rate


def _tolerance(grid: np.ndarray) -> float:
    step = float(grid[1] - grid[0]) if grid.size > 1 else 1.0
    return 1e-6 * step


def _median_step(t: np.ndarray) -> float:
    steps = np.diff(t)
    steps = steps[steps > 0]
    return float(np.median(steps)) if steps.size else float("inf")


def _anti_alias(t: np.ndarray, v: np.ndarray, breaks: np.ndarray, rate: float) -> np.ndarray:
    """Low-pass ``v`` at 0.4 × ``rate`` per run between ``breaks`` (pair indices of gaps)."""
    fs = 1.0 / _median_step(t)
    if not fs > 1.5 * rate:
        return v
    sos = butter(_ORDER, _CUTOFF * rate, fs=fs, output="sos")
    out = v.copy()
    padlen = 3 * (2 * len(sos) + 1)
    for seg in np.split(np.arange(v.size), breaks + 1):
        if seg.size > padlen:
            out[seg] = sosfiltfilt(sos, v[seg], padlen=padlen)
    return out


def linear(
    time: np.ndarray,
    values: np.ndarray,
    grid: np.ndarray,
    *,
    max_gap: float,
    rate: float,
    anti_alias: bool = True,
    nan_over_gaps: bool = False,
) -> tuple[np.ndarray, Counts, list[Gap]]:
    """Linear interpolation of the finite samples onto ``grid``.

    Parameters
    ----------
    time, values
        The source samples (time strictly increasing; NaN where missing).
    grid
        The output times.
    max_gap
        Consecutive finite samples farther apart than this [s] form a gap that is returned;
        with ``nan_over_gaps`` the rows in it are NaN (labels), else they are bridged and the
        caller decides (sensors: an error).
    rate
        The output rate [Hz], for the anti-alias filter.
    anti_alias
        Low-pass the samples first when they are faster than 1.5× ``rate``.

    Returns
    -------
    values, counts, gaps
        The output values, the counts, and the gaps longer than ``max_gap``.
    """
    _, pos, counts, out = _empty_output(values, grid)
    if pos.size == 0:
        return out, counts, []
    tv, vv = time[pos], values[pos]
    dt = np.diff(tv)
    missing_between = np.diff(pos) > 1
    filled_pair = missing_between | (dt > GAP_STEPS * _median_step(tv))
    long_pair = dt > max_gap
    if anti_alias:
        vv = _anti_alias(tv, vv, np.flatnonzero(filled_pair), rate)
    out = np.interp(grid, tv, vv)
    tol = _tolerance(grid)
    inside = (grid >= tv[0] - tol) & (grid <= tv[-1] + tol)
    right = np.clip(np.searchsorted(tv, grid - tol), 0, tv.size - 1)
    left = np.clip(right - 1, 0, tv.size - 1)
    exact = inside & ((np.abs(tv[right] - grid) <= tol) | (np.abs(tv[left] - grid) <= tol))
    pair = np.clip(right - 1, 0, max(dt.size - 1, 0))
    between = inside & ~exact
    in_filled = between & (filled_pair[pair] if dt.size else False)
    in_long = between & (long_pair[pair] if dt.size else False)
    out[~inside] = np.nan
    if nan_over_gaps:
        out[in_long] = np.nan
    counts.exact = int(exact.sum())
    counts.nan = int(np.isnan(out).sum())
    counts.filled = int((in_filled & ~np.isnan(out)).sum())
    counts.interpolated = grid.size - counts.exact - counts.filled - counts.nan
    if grid.size:
        first = int(np.searchsorted(tv, grid[0] + tol, side="right")) - 1
        last = int(np.searchsorted(tv, grid[-1] - tol, side="left"))
        counts.dropped = max(first, 0) + max(tv.size - 1 - last, 0)
    gaps = [Gap(int(pos[k]), int(pos[k + 1]), float(dt[k])) for k in np.flatnonzero(long_pair)]
    return out, counts, gaps


def _empty_output(
    values: np.ndarray, grid: np.ndarray
) -> tuple[np.ndarray, np.ndarray, Counts, np.ndarray]:
    """The finite mask and positions of ``values``, the counts, and an all-NaN output (with
    its counts final when no value is finite)."""
    valid = np.isfinite(values)
    pos = np.flatnonzero(valid)
    counts = Counts(nan=grid.size if pos.size == 0 else 0)
    return valid, pos, counts, np.full(grid.size, np.nan)


def hold(time: np.ndarray, values: np.ndarray, grid: np.ndarray) -> tuple[np.ndarray, Counts]:
    """Zero-order hold: each row takes the latest finite sample at or before its time.

    A row whose latest source row is NaN holds the last finite command and is counted as
    filled; rows before the first command are NaN.
    """
    valid, pos, counts, out = _empty_output(values, grid)
    if pos.size == 0:
        return out, counts
    tol = _tolerance(grid)
    tv = time[pos]
    k = np.searchsorted(tv, grid + tol, side="right") - 1
    have = k >= 0
    out[have] = values[pos[k[have]]]
    latest = np.searchsorted(time, grid + tol, side="right") - 1
    exact = have & (np.abs(tv[np.maximum(k, 0)] - grid) <= tol)
    filled = have & ~exact & ~valid[np.maximum(latest, 0)]
    counts.exact = int(exact.sum())
    counts.filled = int(filled.sum())
    counts.nan = int((~have).sum())
    counts.interpolated = grid.size - counts.exact - counts.filled - counts.nan
    first_used = int(k[have][0]) if have.any() else tv.size
    counts.dropped = first_used + int((tv > grid[-1] + tol).sum())
    return out, counts


def place_frames(
    time: np.ndarray, frames: np.ndarray, grid: np.ndarray, rate: float
) -> tuple[np.ndarray, Counts, int]:
    """Put each complete frame (a row of ``frames`` with no NaN) on its nearest grid row.

    A frame farther than half a step from every row is outside the span; when two frames
    share a row, the nearer one is kept. Returns the (len(grid), K) values, the counts and
    the number of incomplete frames (some but not all values NaN), which are dropped.
    """
    complete = np.all(np.isfinite(frames), axis=1)
    incomplete = int((np.any(np.isfinite(frames), axis=1) & ~complete).sum())
    out = np.full((grid.size, frames.shape[1]), np.nan)
    counts = Counts()
    tf, vf = time[complete], frames[complete]
    if grid.size == 0:
        return out, counts, incomplete
    row = np.rint((tf - grid[0]) * rate).astype(np.int64)
    half = 0.5 / rate + _tolerance(grid)
    ok = (row >= 0) & (row < grid.size)
    ok[ok] &= np.abs(tf[ok] - grid[row[ok]]) <= half
    rows, dist, idx = row[ok], np.abs(tf[ok] - grid[row[ok]]), np.flatnonzero(ok)
    order = np.lexsort((dist, rows))
    first = np.r_[True, np.diff(rows[order]) != 0]
    chosen = idx[order[first]]
    out[row[chosen]] = vf[chosen]
    counts.exact = int(chosen.size)
    counts.nan = grid.size - counts.exact
    counts.dropped = int(tf.size - chosen.size) + incomplete
    return out, counts, incomplete
