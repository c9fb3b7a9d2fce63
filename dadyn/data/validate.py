"""Validation of canonical recording tables, with messages that point at the file, column and row.

Row numbers are 0-based positions among the data rows, whatever the table's index: ``row 17`` is
the 18th data row, which is line 19 of a CSV file (its header is line 1).
"""

from __future__ import annotations

import difflib
import math
from collections import Counter
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from dadyn.data.ranges import check_table
from dadyn.data.schema import (
    FIN_FREQ_COLUMN,
    SENSOR_COLUMNS,
    ColumnRole,
    column_role,
    count_fins,
    fin_indices,
    known_columns,
)
from dadyn.errors import DadynError, Issue
from dadyn.names import name_issue

if TYPE_CHECKING:
    from dadyn.data.recording import Recording
    from dadyn.robot import RobotDescriptor

__all__ = [
    "SAMPLE_RATE_TOLERANCE",
    "RecordingError",
    "validate_recording",
    "validate_table",
]

SAMPLE_RATE_TOLERANCE = 0.01
"""Largest relative difference between the median time step and ``1 / sample_rate``."""
MIN_ROWS = 2
"""The fewest rows of a recording: one time step, which labels and windows need."""


class RecordingError(DadynError):
    """A recording that cannot be read or is not canonical; ``str()`` lists every issue.

    Attributes
    ----------
    issues
        The :class:`~dadyn.errors.Issue` s, in the order they were found (at least one).
    """


class _Collector:
    def __init__(self, source: str) -> None:
        self.source = source
        self.problems: list[Issue] = []

    def add(self, message: str, column: str | None = None, row: int | None = None) -> None:
        self.problems.append(Issue(self.source, None, message, column=column, row=row))


_Add = Callable[..., None]


def _fmt(value: float) -> str:
    return repr(float(value))


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _fin_span(n: int) -> str:
    return "fin1" if n == 1 else f"fin1..fin{n}"


def _is_real_numeric(dtype: Any) -> bool:
    return (
        pd.api.types.is_numeric_dtype(dtype)
        and not pd.api.types.is_bool_dtype(dtype)
        and not pd.api.types.is_complex_dtype(dtype)
    )


def _example_value(column: pd.Series) -> tuple[int | None, Any]:
    """The first value that does not convert to a number, else the first non-null value."""
    notna = column.notna().to_numpy()
    try:
        coerced = pd.to_numeric(column, errors="coerce")
        bad = notna & coerced.isna().to_numpy()
    except (TypeError, ValueError):
        bad = notna
    if pd.api.types.is_bool_dtype(column.dtype):
        bad = notna
    candidates = np.flatnonzero(bad) if bad.any() else np.flatnonzero(notna)
    if candidates.size == 0:
        return None, None
    row = int(candidates[0])
    value = column.iloc[row]
    if isinstance(value, np.generic):
        value = value.item()
    return row, value


def _short_repr(value: Any, limit: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _role_plural(role: ColumnRole) -> str:
    return {"label": "labels", "pose": "poses", "diagnostic": "diagnostics"}.get(role, role)


def validate_table(
    table: pd.DataFrame,
    *,
    source: str,
    n_fins: int | None = None,
    sample_rate: float | None = None,
    robot: str | None = None,
) -> list[Issue]:
    """Check a table against the canonical recording format.

    Checks, in this order: at least :data:`MIN_ROWS` rows; duplicated column names; unknown
    columns; missing sensor columns; fin columns (``fin{i}_amp`` and ``fin{i}_offset`` for
    every fin 1..n, no gaps); the frequency (``fin_freq`` or ``fin{i}_freq`` for every fin, not
    both); the fin count against ``n_fins``; per column of a table with rows, a real numeric
    dtype (not bool, not complex) and finite values (sensor, fin and frequency columns must be
    finite; labels, poses and diagnostics may be NaN but not infinite); ``time`` strictly
    increasing; the median time step against ``1 / sample_rate`` within 1 %.

    Parameters
    ----------
    table
        The recording table.
    source
        Where the table comes from (a file path), the first part of every message.
    n_fins
        The robot's fin count, or ``None`` to accept any.
    sample_rate
        The expected sample rate [Hz], or ``None`` to skip the check.
    robot
        The robot's name, for messages.

    Returns
    -------
    list[Issue]
        Every problem found; empty for a canonical table. Row numbers are 0-based data rows
        (``row 17`` is the 18th data row). Messages read e.g.
        ``"runs/a.csv: column 'time', row 17: time does not increase (12.34 after 12.36)"``.
    """
    if not isinstance(table, pd.DataFrame):
        raise TypeError(f"validate_table expects a pandas DataFrame, got {type(table).__name__}")
    if n_fins is not None and n_fins < 1:
        raise ValueError(f"n_fins must be at least 1, got {n_fins}")
    if sample_rate is not None and not (math.isfinite(sample_rate) and sample_rate > 0):
        raise ValueError(f"sample_rate must be a positive number of Hz, got {sample_rate}")

    found = _Collector(source)
    add = found.add

    names = [str(c) for c in table.columns]
    counts = Counter(names)
    present = set(names)
    unique = list(dict.fromkeys(names))
    n_found = count_fins(unique)

    _check_rows(add, len(table))

    _check_names(add, counts, max(n_found, n_fins or 0, 1))
    _check_fin_columns(add, present, n_found, n_fins)

    if n_fins is not None and n_found and n_found != n_fins:
        who = f"robot {robot!r}" if robot else "the robot"
        add(f"has {_plural(n_found, 'fin')} ({_fin_span(n_found)}), {who} has {n_fins}")

    time: np.ndarray | None = None
    for name in unique if len(table) else []:
        role = column_role(name)
        if role is None or counts[name] > 1:
            continue
        values = _check_values(add, table[name], name, role)
        if name == "time":
            time = values

    if time is not None and len(time) >= 2:
        _check_time(add, time, sample_rate)
    return found.problems


def _check_rows(add: _Add, n_rows: int) -> None:
    """At least :data:`MIN_ROWS` rows."""
    if n_rows == 0:
        add("the table has no rows")
    elif n_rows < MIN_ROWS:
        add(
            f"the table has {_plural(n_rows, 'row')}; a recording needs at least {MIN_ROWS} "
            "(one time step)"
        )


def _check_names(add: _Add, counts: Counter[str], vocabulary_fins: int) -> None:
    """Duplicated, unknown (with a close known name) and missing sensor columns."""
    for name, count in counts.items():
        if count > 1:
            add(f"appears {count} times; each column must appear once", column=name)
    vocabulary = known_columns(vocabulary_fins)
    for name in counts:
        if column_role(name) is None:
            close = difflib.get_close_matches(name, vocabulary, n=1, cutoff=0.75)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            add(f"unknown column{hint}", column=name)
    for name in SENSOR_COLUMNS:
        if name not in counts:
            add("required column is missing", column=name)


def _check_fin_columns(add: _Add, present: set[str], n_found: int, n_fins: int | None) -> None:
    if n_found == 0:
        if n_fins is not None:
            expected = ", ".join(
                f"fin{i}_{field}" for i in range(1, n_fins + 1) for field in ("amp", "offset")
            )
        else:
            expected = "fin{i}_amp and fin{i}_offset for each fin i = 1..n"
        add(f"no fin columns (expected {expected})")
    for i in range(1, n_found + 1):
        for field, other in (("amp", "offset"), ("offset", "amp")):
            name = f"fin{i}_{field}"
            if name in present:
                continue
            partner = f"fin{i}_{other}"
            if partner in present:
                add(f"required column is missing ({partner} is present without it)", column=name)
            else:
                add(
                    f"required column is missing (fins are numbered 1..{n_found} without gaps)",
                    column=name,
                )

    per_fin = [i for i in fin_indices(present) if f"fin{i}_freq" in present]
    shared = FIN_FREQ_COLUMN in present
    if shared and per_fin:
        listed = ", ".join(f"fin{i}_freq" for i in per_fin)
        add(
            f"both fin_freq and per-fin frequencies ({listed}); give one form",
            column=FIN_FREQ_COLUMN,
        )
    elif not shared and not per_fin:
        add(
            "required column is missing (give fin_freq, or fin{i}_freq for every fin)",
            column=FIN_FREQ_COLUMN,
        )
    elif per_fin:
        for i in range(1, n_found + 1):
            if f"fin{i}_freq" not in present:
                add(
                    "required column is missing (per-fin frequencies need fin{i}_freq for every "
                    "fin)",
                    column=f"fin{i}_freq",
                )


def _check_values(add: _Add, column: pd.Series, name: str, role: ColumnRole) -> np.ndarray | None:
    """Check dtype and finiteness; return the values as float64, or ``None`` if they are bad."""
    if not _is_real_numeric(column.dtype):
        row, value = _example_value(column)
        example = "" if row is None else f" (value {_short_repr(value)})"
        add(f"dtype is {column.dtype}, not numeric{example}", column=name, row=row)
        return None
    values = column.to_numpy(dtype=np.float64, na_value=np.nan)
    if role.may_be_nan:
        bad = np.flatnonzero(np.isinf(values))
        kind = "infinite"
        rule = f"; {_role_plural(role)} may be NaN, never infinite"
    else:
        bad = np.flatnonzero(~np.isfinite(values))
        kind = "non-finite"
        rule = ""
    if bad.size:
        first = int(bad[0])
        which = f"the only {kind} row" if bad.size == 1 else f"the first of {bad.size} {kind} rows"
        add(f"{_fmt(values[first])} in a {role} column ({which}{rule})", column=name, row=first)
        return None
    return values


def _check_time(add: _Add, time: np.ndarray, sample_rate: float | None) -> None:
    steps = np.diff(time)
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        row = int(bad[0]) + 1
        more = f"; {bad.size} such rows in all" if bad.size > 1 else ""
        add(
            f"time does not increase ({_fmt(time[row])} after {_fmt(time[row - 1])}){more}",
            column="time",
            row=row,
        )
        return
    if sample_rate is None:
        return
    step = float(np.median(steps))
    if abs(step * sample_rate - 1.0) > SAMPLE_RATE_TOLERANCE:
        add(
            f"median time step {step:.6g} s ({1.0 / step:.6g} Hz) does not match the sample "
            f"rate {sample_rate:g} Hz (tolerance 1 %)",
            column="time",
        )


def _other_robot(source: str, named: str, robot: str, robot_source: str | None) -> Issue:
    """A sidecar that names another robot than the one it is read as."""
    where = f" ({robot_source})" if robot_source else ""
    return Issue(
        source,
        None,
        f"field 'robot' is {named!r}, but the recording is read as robot {robot!r}{where}; "
        "fix the sidecar's robot or move the recording to its robot's folder",
    )


def validate_recording(
    recording: Recording,
    *,
    source: str,
    descriptor: RobotDescriptor | None = None,
    sidecar: str | None = None,
    warnings: list[Issue] | None = None,
    robot_source: str | None = None,
) -> list[Issue]:
    """Check a recording's table against its sidecar and, if given, the robot's descriptor.

    The table's time step is checked against the sidecar's ``sample_rate``; with a
    ``descriptor`` the fin count is checked against ``descriptor.n_fins``, the sidecar's
    ``sample_rate`` against ``descriptor.sample_rate`` (within 1 %) and its ``robot`` against
    ``descriptor.name``. A table in the canonical format then gets the physical range checks
    of :func:`dadyn.data.ranges.check_table`: their errors are returned with the others, their
    warnings appended to ``warnings``.

    Parameters
    ----------
    recording
        The recording.
    source
        Where its table comes from, for messages.
    descriptor
        The robot that made it, or ``None``.
    sidecar
        Where its metadata come from, for messages (default: ``source``).
    warnings
        Receives the range checks' warnings (dropped when ``None``).
    robot_source
        Where the descriptor comes from (a ``robot.toml``), for messages.

    Returns
    -------
    list[Issue]
        Every problem found; empty for a canonical recording.
    """
    meta = recording.meta
    meta_source = sidecar if sidecar is not None else source
    rate_ok = math.isfinite(meta.sample_rate)
    problems = validate_table(
        recording.table,
        source=source,
        n_fins=descriptor.n_fins if descriptor is not None else None,
        sample_rate=meta.sample_rate if rate_ok else None,
        robot=descriptor.name if descriptor is not None else None,
    )
    if not problems:
        ranges = check_table(recording.table, source=source, descriptor=descriptor)
        problems += ranges.errors
        if warnings is not None:
            warnings += ranges.warnings
    if descriptor is not None and meta.robot != descriptor.name:
        problems.append(_other_robot(meta_source, meta.robot, descriptor.name, robot_source))
    if not meta.recording_id.strip():
        problems.append(Issue(meta_source, None, "field 'recording_id' is empty"))
    elif unsafe := name_issue("recording id", meta.recording_id, meta_source, "recording_id"):
        problems.append(unsafe)
    if not rate_ok:
        message = f"field 'sample_rate' is {meta.sample_rate}, not finite"
        problems.append(Issue(meta_source, None, message))
    elif (
        descriptor is not None
        and abs(meta.sample_rate / descriptor.sample_rate - 1.0) > SAMPLE_RATE_TOLERANCE
    ):
        problems.append(
            Issue(
                meta_source,
                None,
                f"field 'sample_rate' is {meta.sample_rate:g} Hz, robot {descriptor.name!r} "
                f"records at {descriptor.sample_rate:g} Hz",
            )
        )
    return problems
