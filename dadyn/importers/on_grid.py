"""The source signals on the recording's fixed-rate grid, one :class:`Column` each.

Constants are repeated, sensors interpolated (angles unwrapped first, gaps over their
``max_gap`` are errors), labels interpolated (NaN over gaps), commands held and poses placed
frame by frame (:mod:`dadyn.importers.resample`). Each column keeps its counts for the import
report (:func:`column_report`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dadyn.data.ranges import UNIT_RATIO, yaw_gyro_ratio
from dadyn.data.schema import POSE_COLUMNS
from dadyn.importers.errors import Issue, SourceError
from dadyn.importers.mapping import ImportMapping
from dadyn.importers.report import ColumnReport
from dadyn.importers.resample import Counts, hold, linear, place_frames
from dadyn.importers.signal_checks import WRAPPED, rate_in
from dadyn.importers.signals import Signal, SourceData

__all__ = ["Column", "column_report", "resample", "yaw_against_gyro"]


@dataclass
class Column:
    """One canonical column on the grid: its values, counts, signal (None when derived), how
    it was made and where it comes from, in words."""

    values: np.ndarray
    counts: Counts
    signal: Signal | None
    kind: str
    source: str


def _wrap(x: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - x, 2.0 * np.pi)


def _gap_issue(s: Signal, gap_a: int, gap_b: int, seconds: float) -> Issue:
    t = s.time
    if gap_b - gap_a > 1:
        first, last = int(s.rows[gap_a + 1]), int(s.rows[gap_b - 1])
        return s.place.issue(
            f"{gap_b - gap_a - 1} missing values in a row (t = {t[gap_a + 1]:.3f}–"
            f"{t[gap_b - 1]:.3f} s): a gap of {seconds:.3g} s, longer than max_gap = "
            f"{s.max_gap:g} s; raise max_gap to bridge it, or cut the log there",
            first,
            last,
        )
    a, b = int(s.rows[gap_a]), int(s.rows[gap_b])
    return s.timebase.issue(
        f"time jumps from {t[gap_a]:.3f} to {t[gap_b]:.3f} s between "
        f"{s.timebase.rows(a)} and {s.timebase.rows(b)}: a gap of {seconds:.3g} s, longer than "
        f"max_gap = {s.max_gap:g} s; raise max_gap to bridge it, or cut the log there"
    )


def _linear_column(
    s: Signal,
    mapping: ImportMapping,
    grid: np.ndarray,
    span: tuple[float, float],
    errors: list[Issue],
) -> Column:
    """Interpolate a sensor or label signal (angles unwrapped first); gaps over its ``max_gap``
    inside ``span`` are errors for sensors, NaN for labels."""
    values = s.values
    wrapped = s.name in WRAPPED and np.nanmax(np.abs(values)) <= math.pi + 1e-6
    if s.name in WRAPPED:
        finite = np.isfinite(values)
        values = values.copy()
        values[finite] = np.unwrap(values[finite])
    label = s.kind == "labels"
    out, counts, gaps = linear(
        s.time,
        values,
        grid,
        max_gap=mapping.labels.max_gap if label else s.max_gap,
        rate=mapping.sample_rate,
        anti_alias=mapping.anti_alias,
        nan_over_gaps=label,
    )
    if not label:
        tol = 1e-9
        start, end = span
        errors += [
            _gap_issue(s, g.a, g.b, g.seconds)
            for g in gaps
            if s.time[g.b] > start + tol and s.time[g.a] < end - tol
        ]
    return Column(_wrap(out) if wrapped else out, counts, s, s.kind, s.source)


def resample(
    data: SourceData,
    mapping: ImportMapping,
    grid: np.ndarray,
    span: tuple[float, float],
    errors: list[Issue],
) -> dict[str, Column]:
    """Every signal on the grid: constants repeated, sensors interpolated, commands held,
    poses placed frame by frame; a sensor's gaps over its ``max_gap`` inside ``span`` are
    appended to ``errors``.

    Raises
    ------
    SourceError
        The poses come from more than one time base.
    """
    columns: dict[str, Column] = {}
    for s in data.signals:
        if s.kind == "constant":
            values = np.full(grid.size, s.constant)
            columns[s.name] = Column(values, Counts(exact=grid.size), s, "constant", s.source)
        elif s.kind in ("linear", "labels"):
            columns[s.name] = _linear_column(s, mapping, grid, span, errors)
        elif s.kind == "hold":
            out, counts = hold(s.time, s.values, grid)
            columns[s.name] = Column(out, counts, s, "hold", s.source)
    by_name = {s.name: s for s in data.signals}
    poses = [by_name[c] for c in POSE_COLUMNS if c in by_name]
    if poses and any(p.time is not poses[0].time for p in poses):
        raise SourceError(
            Issue(
                str(data.path),
                ", ".join(p.place.what for p in poses),
                "pose_x, pose_y and pose_yaw must come from one time base (one file or topic)",
            )
        )
    if poses:
        frames = np.column_stack([p.values for p in poses])
        placed, counts, _ = place_frames(poses[0].time, frames, grid, mapping.sample_rate)
        for j, p in enumerate(poses):
            columns[p.name] = Column(placed[:, j], counts, p, "frames", p.source)
    return columns


def yaw_against_gyro(columns: dict[str, Column], rate: float) -> Issue | None:
    """Yaw in degrees or gyro_z in deg/s, told by :func:`dadyn.data.ranges.yaw_gyro_ratio`
    on the resampled signals."""
    yaw, gz = columns.get("yaw"), columns.get("gyro_z")
    if yaw is None or gz is None or yaw.signal is None or gz.signal is None:
        return None
    if yaw.kind == "constant" or gz.kind == "constant":
        return None
    ratio = yaw_gyro_ratio(yaw.values, gz.values, rate)
    if ratio is None:
        return None
    if ratio > UNIT_RATIO:
        s, unit = yaw.signal, "deg"
        what = f"yaw turns {ratio:.3g}× faster than gyro_z integrates"
    elif ratio < 1.0 / UNIT_RATIO:
        s, unit = gz.signal, "deg/s"
        what = f"gyro_z integrates {1.0 / ratio:.3g}× faster than yaw turns"
    else:
        return None
    hint = f"; {s.unit_hint.replace('deg', unit)}" if s.unit_hint else ""
    words = "degrees" if unit == "deg" else "degrees per second"
    return s.place.issue(f"{what}: {s.name} looks like {words}{hint}")


def column_report(name: str, col: Column) -> ColumnReport:
    """The import report's row of one column: what came in and how each output row was made."""
    s, c = col.signal, col.counts
    constant = col.kind in ("constant", "derived") or s is None
    return ColumnReport(
        column=name,
        source=col.source,
        kind=col.kind,  # type: ignore[arg-type]
        rate_in=None if constant else rate_in(s),
        samples_in=0 if constant else s.samples_in,
        missing_in=0 if constant else int((~np.isfinite(s.values)).sum()),
        dropped=0 if constant else s.dropped_in + c.dropped,
        exact=c.exact,
        interpolated=c.interpolated,
        filled=c.filled,
        nan_out=c.nan,
    )
