"""The checks of each source signal before resampling, and the recording's span.

All-NaN and stuck sensors, angles that look like degrees and values beyond their physical range
(:mod:`dadyn.data.ranges`) are errors; single-sample spikes are dropped with a warning, so that
no filter smears them over the rows around. :func:`recording_span` is where every timed signal
has values; the signals cut at its ends, and those upsampled, are warnings.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from dadyn.data.ranges import (
    SPIKE_COLUMNS,
    SPIKE_Z,
    Bound,
    RangeCheck,
    bound_of,
    check_column,
    column_bounds,
    rows_text,
    spike_rows,
)
from dadyn.data.schema import SENSOR_COLUMNS
from dadyn.importers.checks import degrees_problem, longest_run
from dadyn.importers.errors import Issue, SourceError
from dadyn.importers.mapping import ImportMapping
from dadyn.importers.signals import Signal, SourceData

if TYPE_CHECKING:
    from dadyn.robot import RobotDescriptor

__all__ = [
    "WRAPPED",
    "check_signals",
    "cut_warnings",
    "rate_in",
    "recording_span",
    "slow_warnings",
]

WRAPPED = ("roll", "yaw")
"""The angles kept in (-π, π]: unwrapped before resampling, wrapped again after."""
_CUT_WARN = 0.5
_MIN_STUCK_SAMPLES = 10


def _span_text(s: Signal) -> str:
    t = s.time[np.isfinite(s.values)]
    return f"{s.name} {t[0]:.3f}–{t[-1]:.3f} s" if t.size else f"{s.name} (no values)"


def _drop_spikes(s: Signal, warnings: list[str]) -> None:
    """Set a sensor's single-sample spikes to NaN before resampling, so that no filter
    smears them over the rows around; the warning names the source rows."""
    if s.kind != "linear" or s.name not in SPIKE_COLUMNS:
        return
    spikes = spike_rows(s.values, angle=s.name in WRAPPED)
    if spikes.size == 0:
        return
    rows = s.rows[spikes]
    worst = s.values[spikes[np.argmax(np.abs(s.values[spikes]))]]
    where = s.place.issue("", int(rows[0])).where
    warnings.append(
        f"{where}: {s.name}: {rows_text(rows, s.values.size)} dropped as single-sample spikes "
        f"(robust z-score of the steps into and out of them > {SPIKE_Z:g}; worst "
        f"{float(worst):.6g} in SI units) before resampling, and interpolated over; check the "
        "sensor or its logger"
    )
    s.values = s.values.copy()
    s.values[spikes] = np.nan


def _check_ranges(
    s: Signal, bounds: dict[str, Bound], errors: list[Issue], warnings: list[str]
) -> None:
    """The physical range of a signal's SI values (:mod:`dadyn.data.ranges`), at source rows."""
    bound = bound_of(s.name, bounds)
    if bound is None:
        return
    found = RangeCheck()

    def locate(message: str, idx: np.ndarray) -> Issue:
        hint = f" ({s.unit_hint})" if s.unit_hint else ""
        return s.place.issue(f"{message}{hint}", int(s.rows[idx[0]]))

    check_column(s.name, s.values, bound, locate, found, rows=s.rows)
    errors += found.errors
    warnings += [f"{w.where}: {w.message}" for w in found.warnings]


def _check_signal(
    s: Signal,
    mapping: ImportMapping,
    bounds: dict[str, Bound],
    errors: list[Issue],
    warnings: list[str],
) -> None:
    """All-NaN and stuck sensors, spikes (dropped), angles that look like degrees, and values
    beyond their physical range."""
    finite = np.isfinite(s.values)
    if s.kind in ("linear", "hold") and not finite.any():
        errors.append(s.place.issue(f"all {s.values.size} values are missing (NaN)"))
        return
    _drop_spikes(s, warnings)
    why = degrees_problem(s.name, s.values) if mapping.checks.degrees else None
    if why:
        errors.append(s.place.issue(f"{s.name}: {why}: looks like degrees; {s.unit_hint}"))
    else:
        _check_ranges(s, bounds, errors, warnings)
    if s.kind != "linear" or s.name not in SENSOR_COLUMNS:
        return
    finite = np.isfinite(s.values)
    values, times, rows = s.values[finite], s.time[finite], s.rows[finite]
    start, length = longest_run(values)
    if length == values.size and length >= _MIN_STUCK_SAMPLES:
        errors.append(
            s.place.issue(
                f"{s.name} is stuck at {float(values[0]):.6g}: all {length} samples have this "
                "one value (a dead sensor?); if the robot has no such sensor, map a constant "
                f"([columns.{s.name}] value = ...)"
            )
        )
    elif length > 1:
        seconds = float(times[start + length - 1] - times[start])
        if seconds >= mapping.checks.stuck_seconds:
            where = s.place.rows(int(rows[start]), int(rows[start + length - 1]))
            warnings.append(
                f"{s.place.what}: {s.name} is stuck at {float(values[start]):.6g} for "
                f"{seconds:.3g} s at {where}"
            )


def check_signals(
    data: SourceData,
    mapping: ImportMapping,
    warnings: list[str],
    descriptor: RobotDescriptor | None,
) -> None:
    """Check every signal of ``data``; warnings are appended to ``warnings``.

    Raises
    ------
    SourceError
        Every error found, in the signals' order.
    """
    errors: list[Issue] = []
    bounds = column_bounds(descriptor, gravity=True)
    for s in data.signals:
        if s.kind != "constant":
            _check_signal(s, mapping, bounds, errors, warnings)
        else:
            _check_ranges(s, bounds, errors, warnings)
    if errors:
        raise SourceError(errors)


def recording_span(signals: list[Signal], rate: float, source: str) -> tuple[float, float]:
    """Source times [s] of the recording's first and last row: from the latest start of a
    sensor or command to the earliest end of a sensor (commands are held past their last).

    Raises
    ------
    SourceError
        No sensor comes from the log, or the signals do not overlap for one sample period.
    """
    timed = [s for s in signals if s.kind in ("linear", "hold") and np.isfinite(s.values).any()]
    firsts = {s.name: float(s.time[np.isfinite(s.values)][0]) for s in timed}
    lasts = {s.name: float(s.time[np.isfinite(s.values)][-1]) for s in timed if s.kind == "linear"}
    if not lasts:
        raise SourceError(
            Issue(source, None, "no sensor comes from the log (all are constants): nothing to time")
        )
    start, end = max(firsts.values()), min(lasts.values())
    if end - start < 1.0 / rate:
        spans = ", ".join(_span_text(s) for s in timed)
        raise SourceError(
            Issue(source, None, f"the mapped signals do not overlap in time: {spans}")
        )
    return start, end


def cut_warnings(signals: list[Signal], start: float, end: float) -> list[str]:
    """Warnings naming the signal that starts last or ends first, where more than
    half a second of the others is cut."""
    timed = [s for s in signals if s.kind == "linear" and np.isfinite(s.values).any()]
    out = []
    first = min(float(s.time[np.isfinite(s.values)][0]) for s in timed)
    last = max(float(s.time[np.isfinite(s.values)][-1]) for s in timed)
    if start - first > _CUT_WARN:
        who = max(
            (s for s in signals if s.kind in ("linear", "hold") and np.isfinite(s.values).any()),
            key=lambda s: s.time[np.isfinite(s.values)][0],
        )
        out.append(
            f"the recording starts at t = {start:.3f} s, when {who.name} ({who.source}) starts: "
            f"the first {start - first:.3g} s of the other signals are cut"
        )
    if last - end > _CUT_WARN:
        who = min(timed, key=lambda s: s.time[np.isfinite(s.values)][-1])
        out.append(
            f"the recording ends at t = {end:.3f} s, when {who.name} ({who.source}) ends: "
            f"the last {last - end:.3g} s of the other signals are cut"
        )
    return out


def slow_warnings(signals: list[Signal], rate: float) -> list[str]:
    """Warnings for sensors sampled below the output rate (they are upsampled)."""
    out = []
    for s in signals:
        slow = rate_in(s) if s.kind == "linear" else None
        if slow is not None and slow < 0.95 * rate:
            out.append(
                f"{s.place.what}: {s.name} is sampled at {slow:.4g} Hz, below the output rate "
                f"{rate:g} Hz: upsampled by linear interpolation"
            )
    return out


def rate_in(s: Signal) -> float | None:
    """The median sample rate [Hz] of a signal's finite values (None for fewer than two)."""
    t = s.time[np.isfinite(s.values)]
    steps = np.diff(t)
    steps = steps[steps > 0]
    return float(1.0 / np.median(steps)) if steps.size else None
