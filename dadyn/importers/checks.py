"""Plausibility checks of imported data: time stamps, sample rates, stuck sensors.

The degrees heuristics live with the other range checks in :mod:`dadyn.data.ranges` and are
re-exported here.

Every check names the place it found a problem (:class:`Place`): the file, the column or topic
and the rows, so that a user can open the log at the line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from dadyn.data.ranges import DEGREES_JUMP, DEGREES_SPAN, degrees_problem
from dadyn.importers.errors import Issue

__all__ = [
    "DEGREES_JUMP",
    "DEGREES_SPAN",
    "Place",
    "TimeCheck",
    "check_times",
    "degrees_problem",
    "longest_run",
    "rate_segments",
]

_RATE_WINDOW = 25
_RATE_CHANGE = 0.15


@dataclass(frozen=True)
class Place:
    """Where samples come from: a file, a column or topic, and how its rows are counted.

    Attributes
    ----------
    source
        The file (or bag).
    what
        ``"column 'gx'"``, ``"topic '/imu'"``, ``"topic '/imu' field angular_velocity.x"``.
    row_word
        ``"row"`` (0-based data rows) or ``"message"`` (0-based messages of the topic).
    line_offset
        For CSV files, the line of row 0 (2: the header is line 1); ``None`` otherwise.
    """

    source: str
    what: str
    row_word: str = "row"
    line_offset: int | None = None

    def rows(self, first: int, last: int | None = None) -> str:
        """``row 17 (line 19)``, ``rows 200–349 (lines 202–351)``, ``message 17``."""
        if last is None or last == first:
            text = f"{self.row_word} {first}"
            if self.line_offset is not None:
                text += f" (line {first + self.line_offset})"
            return text
        text = f"{self.row_word}s {first}–{last}"
        if self.line_offset is not None:
            text += f" (lines {first + self.line_offset}–{last + self.line_offset})"
        return text

    def issue(self, message: str, first: int | None = None, last: int | None = None) -> Issue:
        """An :class:`Issue` at this place (and rows, if given)."""
        where = self.what if first is None else f"{self.what}, {self.rows(first, last)}"
        return Issue(self.source, where, message)


@dataclass
class TimeCheck:
    """The outcome of :func:`check_times`.

    Attributes
    ----------
    keep
        Rows to keep: finite times, exact duplicates removed.
    errors
        Times that go back, or repeat with different data.
    warnings
        Rows dropped (no time, exact duplicates) and sample-rate changes.
    dropped
        Reason → number of rows dropped.
    """

    keep: np.ndarray
    errors: list[Issue] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    dropped: dict[str, int] = field(default_factory=dict)


def _more(n: int) -> str:
    return f" (and {n} more)" if n else ""


def _fmt_t(t: float) -> str:
    return f"{t:.6g}"


def check_times(time: np.ndarray, fingerprint: np.ndarray, place: Place) -> TimeCheck:
    """Check a time base: finite, strictly increasing, duplicates only as exact copies.

    Parameters
    ----------
    time
        (N,) time stamps [s] in source order.
    fingerprint
        (N, K) the data of each row (values, or a hash of a message); a row whose time and
        data repeat the previous row's is an exact duplicate and is dropped (and counted).
    place
        Where the time stamps are, for messages.

    Returns
    -------
    TimeCheck
        Rows to keep, errors (time going back, a time repeated with different data) and
        warnings; errors name the first offending row and count the others.
    """
    n = time.size
    keep = np.isfinite(time)
    check = TimeCheck(keep=keep)
    no_time = int(n - keep.sum())
    if no_time:
        bad = np.flatnonzero(~keep)
        check.dropped["no time"] = no_time
        check.warnings.append(
            f"{place.what}: {no_time} row(s) without a time stamp dropped "
            f"(first: {place.rows(int(bad[0]))})"
        )
    rows = np.flatnonzero(keep)
    if rows.size < 2:
        return check
    t = time[rows]
    steps = np.diff(t)
    back = np.flatnonzero(steps < 0)
    if back.size:
        i = int(rows[back[0] + 1])
        prev = int(rows[back[0]])
        check.errors.append(
            place.issue(
                f"time goes back ({_fmt_t(time[i])} after {_fmt_t(time[prev])} at "
                f"{place.rows(prev)}); sort the log or fix its clock{_more(back.size - 1)}",
                i,
            )
        )
    same = np.flatnonzero(steps == 0)
    if same.size:
        a, b = fingerprint[rows[same]], fingerprint[rows[same + 1]]
        equal = np.all((a == b) | (pd.isna(a) & pd.isna(b)), axis=1)
        differ = same[~equal]
        if differ.size:
            i, prev = int(rows[differ[0] + 1]), int(rows[differ[0]])
            check.errors.append(
                place.issue(
                    f"time {_fmt_t(time[i])} repeats {place.rows(prev)} with different values"
                    f"{_more(differ.size - 1)}",
                    i,
                )
            )
        copies = same[equal] + 1
        if copies.size:
            keep[rows[copies]] = False
            check.dropped["duplicate"] = int(copies.size)
            check.warnings.append(
                f"{place.what}: {copies.size} exact duplicate row(s) (same time, same values) "
                f"dropped (first: {place.rows(int(rows[copies[0]]))})"
            )
    if not check.errors:
        segments = rate_segments(time[keep])
        if len(segments) > 1:
            kept = np.flatnonzero(keep)
            parts = ", ".join(
                f"{rate:.4g} Hz from {place.rows(int(kept[a]))}" for a, _, rate in segments[:4]
            )
            more = f" and {len(segments) - 4} more segments" if len(segments) > 4 else ""
            check.warnings.append(
                f"{place.what}: mixed sample rates: {parts}{more}; all are resampled to one rate"
            )
    return check


def rate_segments(time: np.ndarray) -> list[tuple[int, int, float]]:
    """Runs of one sample rate: (first row, last row, rate [Hz]); one run for a steady log.

    The local rate is the running median of the time steps over 25 samples; runs whose rates
    differ by less than 15 % are merged, and runs shorter than the median window are absorbed.
    """
    if time.size < 4 * _RATE_WINDOW:
        return [(0, max(time.size - 1, 0), _rate(np.diff(time)))] if time.size > 1 else []
    steps = pd.Series(np.diff(time))
    local = steps.rolling(_RATE_WINDOW, center=True, min_periods=1).median().to_numpy()
    bucket = np.round(np.log(local) / math.log(1.0 + _RATE_CHANGE)).astype(np.int64)
    cuts = np.flatnonzero(np.diff(bucket)) + 1
    runs = [
        (int(a), int(b) - 1) for a, b in zip(np.r_[0, cuts], np.r_[cuts, steps.size], strict=True)
    ]
    merged: list[list[int]] = []
    for a, b in runs:
        rate = _rate(steps.to_numpy()[a : b + 1])
        if merged:
            pa, pb = merged[-1]
            prev = _rate(steps.to_numpy()[pa : pb + 1])
            short = (b - a + 1) < _RATE_WINDOW or (pb - pa + 1) < _RATE_WINDOW
            if short or abs(rate / prev - 1.0) < _RATE_CHANGE:
                merged[-1][1] = b
                continue
        merged.append([a, b])
    return [(a, b + 1, _rate(steps.to_numpy()[a : b + 1])) for a, b in merged]


def _rate(steps: np.ndarray) -> float:
    steps = steps[steps > 0]
    return float(1.0 / np.median(steps)) if steps.size else float("nan")


def longest_run(values: np.ndarray) -> tuple[int, int]:
    """(first index, length) of the longest run of one repeated finite value (0, 0 if none)."""
    if values.size == 0:
        return 0, 0
    change = np.r_[True, values[1:] != values[:-1], True]
    starts = np.flatnonzero(change)
    lengths = np.diff(starts)
    finite = np.isfinite(values[starts[:-1]])
    if not finite.any():
        return 0, 0
    lengths = np.where(finite, lengths, 0)
    k = int(np.argmax(lengths))
    return int(starts[k]), int(lengths[k])
