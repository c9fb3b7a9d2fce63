"""CSV and Parquet logs: one row per time stamp, one column per signal, any names and units.

Only the mapped columns are read. Rows are numbered from 0 among the data rows, and a CSV
row's line is given too (``row 17 (line 19)``: the header is line 1).
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from dadyn.data.io import lines_text, ragged_csv_lines
from dadyn.errors import format_loc
from dadyn.importers.checks import Place, check_times
from dadyn.importers.errors import Issue, SourceError
from dadyn.importers.mapping import ColumnSpec, ImportMapping
from dadyn.importers.signals import Signal, SourceData, constant_signals, kind_of
from dadyn.importers.units import depth_to_pressure, dimension_of, unit_factor

__all__ = ["TableFormat", "read_tabular", "si_values"]

TableFormat = Literal["csv", "parquet"]
_CSV_LINE0 = 2
_EXACT_CSV: dict[str, str] = (
    {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
)
_LISTED = 30
_PARQUET_MAGIC = b"PAR1"


def si_values(name: str, spec: ColumnSpec, raw: np.ndarray) -> np.ndarray:
    """A mapped column's raw values in SI: ``(raw · scale + offset) · factor(unit)``, then
    ``convert``."""
    factor = unit_factor(dimension_of(name, spec.convert), spec.unit)
    values = (raw * spec.scale + spec.offset) * factor
    if spec.convert == "depth_to_pressure":
        values = depth_to_pressure(
            values,
            water_density=spec.water_density,
            atmospheric_pressure=spec.atmospheric_pressure,
        )
    return values


def _describe(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[0]}" if lines else type(exc).__name__


def _header(path: Path, fmt: TableFormat) -> list[str]:
    source = str(path)
    try:
        if fmt == "csv":
            return [str(c) for c in pd.read_csv(path, nrows=0).columns]
        size = path.stat().st_size
        with path.open("rb") as handle:
            handle.seek(max(size - 4, 0))
            tail = handle.read(4)
        if size < 12 or tail != _PARQUET_MAGIC:
            raise SourceError(
                Issue(
                    source,
                    None,
                    "the file does not end with the Parquet footer ('PAR1'): it is truncated "
                    "or not a Parquet file",
                )
            )
        return list(pq.read_schema(path).names)
    except pd.errors.EmptyDataError:
        raise SourceError(Issue(source, None, "the file is empty")) from None
    except (OSError, ValueError, pa.ArrowException) as exc:
        if isinstance(exc, SourceError):
            raise
        raise SourceError(
            Issue(source, None, f"cannot read the {fmt} file: {_describe(exc)}")
        ) from exc


def _missing_columns(path: Path, header: list[str], needed: dict[str, str]) -> list[Issue]:
    issues = []
    for column, key in needed.items():
        if column in header:
            continue
        close = difflib.get_close_matches(column, header, n=1, cutoff=0.6)
        folded = [h for h in header if h.strip().lower() == column.strip().lower()]
        guess = folded[0] if folded else (close[0] if close else None)
        hint = f"; did you mean {guess!r}?" if guess else ""
        issues.append(
            Issue(str(path), f"column {column!r}", f"not in the file (mapped by {key}){hint}")
        )
    if issues:
        listed = ", ".join(header[:_LISTED])
        more = f", ... ({len(header)} in all)" if len(header) > _LISTED else ""
        issues.append(Issue(str(path), None, f"the file's columns: {listed}{more}"))
    return issues


def _truncated_csv_tail(path: Path, n_fields: int) -> tuple[int, int] | None:
    """(fields, line) of an incomplete last line (no newline, fewer fields than the header)."""
    size = path.stat().st_size
    with path.open("rb") as handle:
        handle.seek(max(size - (1 << 16), 0))
        tail = handle.read()
    if not tail or tail.endswith((b"\n", b"\r")):
        return None
    last = tail.rsplit(b"\n", 1)[-1]
    fields = last.count(b",") + 1
    if fields >= n_fields:
        return None
    with path.open("rb") as handle:
        lines = sum(block.count(b"\n") for block in iter(lambda: handle.read(1 << 20), b""))
    return fields, lines + 1


def _ragged_csv(path: Path, n_fields: int, cut_line: int | None) -> list[str]:
    """Refuse CSV lines with more fields than the header (the columns may be shifted); the
    warning for lines cut short mid-file, whose missing fields become NaN."""
    short, long = ragged_csv_lines(path, n_fields)
    if long:
        raise SourceError(
            Issue(
                str(path),
                lines_text(long),
                f"more fields than the header's {n_fields}: a field separator too many or a "
                "column without a header name, so the columns after it may be shifted; fix "
                "the line(s) or the header",
            )
        )
    short = [(line, fields) for line, fields in short if line != cut_line]
    if not short:
        return []
    if len(short) == 1:
        line, fields = short[0]
        return [
            f"line {line}: {fields} of {n_fields} fields (the line is cut short): its "
            "missing fields are NaN"
        ]
    return [
        f"{lines_text([line for line, _ in short])}: fewer fields than the header's {n_fields} "
        "(the lines are cut short): their missing fields are NaN"
    ]


def _read(path: Path, fmt: TableFormat, columns: list[str]) -> pd.DataFrame:
    source = str(path)
    try:
        if fmt == "csv":
            return pd.read_csv(path, usecols=columns, **_EXACT_CSV)
        return pd.read_parquet(path, columns=columns, engine="pyarrow")
    except pd.errors.ParserError as exc:
        raise SourceError(
            Issue(source, None, f"cannot parse the CSV file: {_describe(exc).split(': ', 1)[1]}")
        ) from exc
    except (OSError, ValueError, pa.ArrowException) as exc:
        raise SourceError(
            Issue(source, None, f"cannot read the {fmt} file: {_describe(exc)}")
        ) from exc


def _numeric(frame: pd.DataFrame, column: str, place: Place) -> tuple[np.ndarray, Issue | None]:
    series = frame[column]
    if pd.api.types.is_bool_dtype(series.dtype):
        return np.full(len(series), np.nan), place.issue("holds true/false, not numbers")
    if pd.api.types.is_numeric_dtype(series.dtype):
        return series.to_numpy(dtype=np.float64, na_value=np.nan), None
    coerced = pd.to_numeric(series, errors="coerce")
    bad = np.flatnonzero(series.notna().to_numpy() & coerced.isna().to_numpy())
    values = coerced.to_numpy(dtype=np.float64, na_value=np.nan)
    if bad.size:
        row = int(bad[0])
        more = f" (and {bad.size - 1} more)" if bad.size > 1 else ""
        return values, place.issue(f"{series.iloc[row]!r} is not a number{more}", row)
    return values, None


def _needed(mapping: ImportMapping) -> dict[str, str]:
    """The file columns to read → the mapping key that names each."""
    needed = {mapping.time.column: "[time] column"}
    for name, spec in mapping.columns.items():
        if spec.source is not None:
            needed.setdefault(spec.source, format_loc(["columns", name]))
    return needed


def _usable_rows(
    path: Path, fmt: TableFormat, frame: pd.DataFrame, n_fields: int
) -> tuple[int, dict[str, int], list[str]]:
    """How many rows to use (a CSV's incomplete last line is not), the rows dropped, and the
    warnings (CSV lines cut short mid-file); CSV lines with extra fields are refused."""
    if len(frame) == 0:
        raise SourceError(Issue(str(path), None, "the file has no data rows"))
    if fmt != "csv":
        return len(frame), {}, []
    cut = _truncated_csv_tail(path, n_fields)
    warnings = _ragged_csv(path, n_fields, None if cut is None else cut[1])
    if cut is None:
        return len(frame), {}, warnings
    fields, line = cut
    warning = (
        f"line {line}: the last line is incomplete ({fields} of {n_fields} fields; "
        "the file looks truncated): dropped"
    )
    return len(frame) - 1, {"truncated": 1}, [*warnings, warning]


def _numeric_columns(
    frame: pd.DataFrame, needed: dict[str, str], source: str, line0: int | None
) -> dict[str, np.ndarray]:
    raw: dict[str, np.ndarray] = {}
    issues = []
    for column in needed:
        place = Place(source, f"column {column!r}", "row", line0)
        values, issue = _numeric(frame, column, place)
        raw[column] = values
        if issue is not None:
            issues.append(issue)
    if issues:
        raise SourceError(issues)
    return raw


def read_tabular(path: Path, fmt: TableFormat, mapping: ImportMapping) -> SourceData:
    """Read the mapped columns of a CSV or Parquet log into SI signals.

    Raises
    ------
    SourceError
        The file is missing, empty, truncated (Parquet) or unparsable; a mapped column is
        absent (with a close name) or not numeric; the time stamps go back or repeat with
        different values. A CSV whose last line is incomplete loses that row, with a warning.
    """
    source = str(path)
    if not path.is_file():
        raise SourceError(Issue(source, None, "file not found"))
    line0 = _CSV_LINE0 if fmt == "csv" else None
    header = _header(path, fmt)
    time_col = mapping.time.column
    needed = _needed(mapping)
    issues = _missing_columns(path, header, needed)
    if issues:
        raise SourceError(issues)
    frame = _read(path, fmt, list(needed))
    n_use, dropped_rows, warnings = _usable_rows(path, fmt, frame, len(header))
    raw = _numeric_columns(frame.iloc[:n_use], needed, source, line0)

    time_place = Place(source, f"column {time_col!r}", "row", line0)
    time = raw[time_col] * unit_factor("s", mapping.time.unit)
    check = check_times(time, np.column_stack([raw[c] for c in needed]), time_place)
    if check.errors:
        raise SourceError(check.errors)
    warnings += check.warnings
    for reason, count in check.dropped.items():
        dropped_rows[reason] = dropped_rows.get(reason, 0) + count
    kept = np.flatnonzero(check.keep)
    if kept.size < 2:
        raise SourceError(time_place.issue("fewer than 2 rows with a time stamp"))
    origin = float(time[kept[0]])
    t = time[kept] - origin

    signals = []
    for name, spec in mapping.columns.items():
        if spec.source is None:
            continue
        signals.append(
            Signal(
                name=name,
                kind=kind_of(name),
                time=t,
                values=si_values(name, spec, raw[spec.source][kept]),
                source=spec.describe(),
                place=Place(source, f"column {spec.source!r}", "row", line0),
                timebase=time_place,
                rows=kept,
                samples_in=len(frame),
                dropped_in=len(frame) - kept.size,
                max_gap=spec.max_gap or mapping.max_gap,
                unit_hint=f'set unit = "deg" in [columns.{name}]',
            )
        )
    signals += constant_signals(mapping, source, t, kept, len(frame), time_place)
    return SourceData(
        path=path,
        format=fmt,
        signals=signals,
        rows_in=len(frame),
        duration_in=float(t[-1]),
        time_origin=origin,
        dropped_rows=dropped_rows,
        warnings=warnings,
    )
