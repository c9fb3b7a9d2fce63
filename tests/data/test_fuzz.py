"""Fuzzing canonical recordings: malformed tables and sidecars are accepted as written, or
refused with one located line per problem; no other exception, no value changed on the way.

Each example starts from a valid table (:func:`tests.data.factory.canonical_table`) and its
sidecar and applies a few drawn mutations: columns dropped, added, renamed or duplicated, fin
numbering gaps, both frequency forms or neither, NaN/±inf/huge cells, non-monotonic or repeated
time, other dtypes (strings, bools, ints, complex, datetimes, categories, nullable), too few
rows, values in other units, broken or mistyped sidecar fields, CSV lines cut short or with a
field too many, an index stored in a Parquet file. The profile is derandomized with no
example database, so CI runs the same examples every time: ``make test-fast`` the first part
of each count in :data:`TABLE_EXAMPLES` and :data:`FILE_EXAMPLES`, ``make test`` both parts
(the second part marked slow).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dadyn.data.io import read_recording, sidecar_path
from dadyn.data.ranges import check_table
from dadyn.data.schema import column_role
from dadyn.data.validate import validate_table
from dadyn.errors import DadynError, Issue
from dadyn.robot import RobotDescriptor
from dadyn_microcat import MICROCAT_DESCRIPTOR
from dadyn_ucat import UCAT_DESCRIPTOR

from .factory import canonical_table
from .fuzzing import FUZZ, assert_located, same

TABLE_EXAMPLES = (200, 1300)
"""In-memory tables checked by ``make test-fast`` and, on top, by ``make test`` (slow)."""
FILE_EXAMPLES = (100, 1200)
"""Tables written and read back, fast and slow."""

SRC = "fuzz/run1.csv"
NEAR_NAMES = [
    "Time",
    "time ",
    "t",
    "gyro-x",
    "gyro_x.1",
    "fin0_amp",
    "fin01_amp",
    "fin1_amps",
    "fin1_freq",
    "fin2_freq",
    "fin9_offset",
    "fin_freq",
    "finfreq",
    "vx",
    "pose_yaw",
    "true_wz",
    "Unnamed: 0",
    "",
    " ",
    "a\nb",
    "é",
    "0",
    "nan",
]
ODD_FLOATS = [
    math.nan,
    math.inf,
    -math.inf,
    1e300,
    -1e300,
    5e-324,
    -0.0,
    0.0,
    1e5,
    54.0,
    -1.0,
    2.0**53 + 1,
]
SCALES = [180.0 / math.pi, math.pi / 180.0, 1e-5, 1e-3, 100.0, 1000.0, -1.0, 0.0, 1e6]
JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**30), max_value=10**30)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=5,
)
DESCRIPTORS: list[RobotDescriptor | None] = [None, UCAT_DESCRIPTOR, MICROCAT_DESCRIPTOR]


@dataclass
class Case:
    """A drawn table and sidecar, and what was done to them (for the failure report)."""

    table: pd.DataFrame
    sidecar: dict[str, Any] | str | bytes | None
    descriptor: RobotDescriptor | None
    suffix: str
    steps: list[str] = field(default_factory=list)
    file_edit: str | None = None
    """A change to the file: to a CSV's text (``"crlf"`` and ``"blank"`` change no value; a
    line cut short, a field too many, a file cut mid-line must be refused), or the index a
    Parquet file stores (an offset range, a named range, ``time``, scattered integers)."""
    edit_line: int = 0


def _column(draw: st.DrawFn, table: pd.DataFrame) -> str | None:
    if table.shape[1] == 0:
        return None
    return str(draw(st.sampled_from([str(c) for c in table.columns])))


def _with_column(table: pd.DataFrame, name: str, values: Any) -> pd.DataFrame:
    """``table`` with ``name`` set (all columns of that name, if it is duplicated)."""
    out = table.copy()
    positions = [i for i, c in enumerate(out.columns) if str(c) == name]
    for i in positions:
        out.isetitem(i, values)
    if not positions:
        out[name] = values
    return out


def _cell(draw: st.DrawFn, table: pd.DataFrame, steps: list[str]) -> pd.DataFrame:
    name = _column(draw, table)
    if name is None or len(table) == 0:
        return table
    row = draw(st.integers(0, len(table) - 1))
    value = draw(st.sampled_from(ODD_FLOATS))
    values = table.loc[:, [c == name for c in table.columns]].iloc[:, 0].to_numpy(copy=True)
    if values.dtype.kind != "f":
        return table
    values[row] = value
    steps.append(f"cell {name}[{row}] = {value!r}")
    return _with_column(table, name, values)


def _dtype(draw: st.DrawFn, table: pd.DataFrame, suffix: str, steps: list[str]) -> pd.DataFrame:
    name = _column(draw, table)
    if name is None:
        return table
    n = len(table)
    values = table.loc[:, [c == name for c in table.columns]].iloc[:, 0].to_numpy()
    if values.dtype.kind != "f":
        return table
    kind = draw(
        st.sampled_from(
            ["str", "junk", "bool", "int", "complex", "datetime", "category", "Int64", "float32"]
        )
    )
    if kind == "str":
        new: Any = [repr(float(v)) for v in values]
    elif kind == "junk":
        new = list(values.astype(object))
        if n:
            new[draw(st.integers(0, n - 1))] = draw(st.sampled_from(["abc", "1,5", "", "--", "∞"]))
    elif kind == "bool":
        new = values > 0
    elif kind == "int":
        new = np.round(np.nan_to_num(values)).astype(np.int64)
    elif kind == "complex":
        new = values.astype(np.complex128)
    elif kind == "datetime":
        new = pd.to_datetime(np.arange(n), unit="s")
    elif kind == "category":
        new = pd.Categorical(np.round(np.nan_to_num(values), 1))
    elif kind == "Int64":
        new = pd.array(np.round(np.nan_to_num(values)).astype(np.int64), dtype="Int64")
        if n:
            new[draw(st.integers(0, n - 1))] = pd.NA
    else:
        if suffix == ".csv":
            return table
        new = values.astype(np.float32)
    steps.append(f"dtype {name} -> {kind}")
    return _with_column(table, name, new)


def _time(draw: st.DrawFn, table: pd.DataFrame, steps: list[str]) -> pd.DataFrame:
    if [str(c) for c in table.columns].count("time") != 1 or len(table) < 2:
        return table
    if table["time"].dtype.kind != "f":
        return table
    t = table["time"].to_numpy(dtype=np.float64, copy=True)
    how = draw(st.sampled_from(["swap", "repeat", "reverse", "ms", "jitter", "constant", "gap"]))
    i = draw(st.integers(1, len(t) - 1))
    if how == "swap":
        t[i - 1], t[i] = t[i], t[i - 1]
    elif how == "repeat":
        t[i] = t[i - 1]
    elif how == "reverse":
        t = t[::-1].copy()
    elif how == "ms":
        t = t * 1000.0
    elif how == "jitter":
        t = t + np.linspace(0.0, 1e-3, t.size) ** 2
    elif how == "constant":
        t[:] = t[0]
    else:
        t[i:] += 10.0
    steps.append(f"time {how} at {i}")
    return _with_column(table, "time", t)


def _columns(draw: st.DrawFn, table: pd.DataFrame, steps: list[str]) -> pd.DataFrame:
    how = draw(st.sampled_from(["drop", "extra", "rename", "duplicate", "freq", "gap", "empty"]))
    name = _column(draw, table)
    if how == "empty" or name is None:
        steps.append("no columns")
        return table.iloc[:, :0] if draw(st.booleans()) else pd.DataFrame()
    if how == "drop":
        steps.append(f"drop {name}")
        return table.loc[:, [c != name for c in table.columns]]
    if how == "extra":
        new = draw(st.sampled_from(NEAR_NAMES) | st.text(max_size=6))
        steps.append(f"extra {new!r}")
        out = table.copy()
        out[new] = np.zeros(len(table))
        return out
    if how == "rename":
        new = draw(st.sampled_from(NEAR_NAMES) | st.sampled_from([str(c) for c in table.columns]))
        steps.append(f"rename {name} -> {new!r}")
        return table.set_axis([new if c == name else c for c in table.columns], axis=1)
    if how == "duplicate":
        steps.append(f"duplicate {name}")
        return pd.concat([table, table.loc[:, [c == name for c in table.columns]]], axis=1)
    if how == "freq":
        out = table.copy()
        if "fin_freq" in out.columns:
            out["fin1_freq"] = out["fin_freq"]
            steps.append("both frequency forms")
        else:
            out["fin_freq"] = 1.0
            steps.append("shared frequency added")
        return out
    renamed = {c: c.replace("fin1_", "fin7_") for c in map(str, table.columns)}
    steps.append("fin1 renamed fin7 (a numbering gap)")
    return table.rename(columns=renamed)


SIDECAR_EDITS = ["value", "drop", "extra", "robot", "rate", "whole", "text", "dupkey"]
TABLE_EDITS = ["cell", "dtype", "time", "columns", "scale", "rows"]
TEXT_EDITS = ["crlf", "blank", "short", "long", "trailing", "cut"]
INDEX_EDITS = ["offset", "frame", "time", "scattered"]


def _sidecar(
    draw: st.DrawFn, how: str, base: dict[str, Any], steps: list[str]
) -> dict[str, Any] | str | bytes | None:
    steps.append(f"sidecar {how}")
    out = dict(base)
    key = draw(st.sampled_from(sorted(base)))
    if how == "value":
        out[key] = draw(JSON_VALUES)
    elif how == "drop":
        del out[key]
    elif how == "extra":
        out[draw(st.sampled_from(["robots", "sample_rate ", "id", "notes"]))] = 1
    elif how == "robot":
        out["robot"] = draw(st.sampled_from(["microcat", "ucat", "bigbot", ""]))
    elif how == "rate":
        out["sample_rate"] = draw(
            st.sampled_from([0.0, -50.0, 49.0, 50.4, 100.0, 1e308, 5e-324, True, "50", 10**400])
        )
    elif how == "whole":
        return draw(st.sampled_from(["[]", "3", '"x"', "null", "true"]))
    elif how == "text":
        return draw(st.sampled_from(["", "{", "{'robot': 1}", b"\xff\xfe{", None]))
    elif how == "dupkey":
        text = json.dumps(out)
        return text[:-1] + f', "sample_rate": {out["sample_rate"]!r}}}'
    return out


def _table_edit(draw: st.DrawFn, how: str, table: pd.DataFrame, case: Case) -> pd.DataFrame:
    steps = case.steps
    if how == "cell":
        return _cell(draw, table, steps)
    if how == "dtype":
        return _dtype(draw, table, case.suffix, steps)
    if how == "time":
        return _time(draw, table, steps)
    if how == "columns":
        return _columns(draw, table, steps)
    if how == "scale" and (name := _column(draw, table)) is not None:
        column = table.loc[:, [c == name for c in table.columns]].iloc[:, 0]
        if column.dtype.kind == "f":
            factor = draw(st.sampled_from(SCALES))
            steps.append(f"scale {name} × {factor:g}")
            return _with_column(table, name, column.to_numpy() * factor)
    if how == "rows":
        keep = draw(st.integers(0, 2))
        steps.append(f"keep {keep} rows")
        return table.iloc[:keep]
    return table


@st.composite
def cases(draw: st.DrawFn) -> Case:
    """A valid table and sidecar with one drawn malformation (of the table, the sidecar or
    the CSV text), and in a quarter of the cases up to three more of the table."""
    descriptor = draw(st.sampled_from(DESCRIPTORS))
    n_fins = draw(st.sampled_from([4, 4, 4, 1, 2, 5]))
    rate = draw(st.sampled_from([50.0, 50.0, 10.0, 200.0]))
    n_rows = draw(st.sampled_from([60, 60, 20, 3, 2]))
    suffix = draw(st.sampled_from([".csv", ".parquet"]))
    table = canonical_table(
        n_rows,
        n_fins=n_fins,
        sample_rate=rate,
        per_fin_freq=draw(st.booleans()),
        labels=draw(st.booleans()),
        poses=draw(st.booleans()),
        seed=draw(st.integers(0, 3)),
    )
    robot = descriptor.name if descriptor is not None else "labbot"
    base = {
        "robot": robot,
        "recording_id": "run1",
        "sample_rate": rate,
        "split": "train",
        "provenance": {"simulator_seed": 0},
    }
    case = Case(table, base, descriptor, suffix, [f"{n_rows} rows, {n_fins} fins, {rate:g} Hz"])
    file_edits = TEXT_EDITS if suffix == ".csv" else INDEX_EDITS
    how = draw(st.sampled_from(["none", *TABLE_EDITS, *SIDECAR_EDITS, *file_edits]))
    if how in SIDECAR_EDITS:
        case.sidecar = _sidecar(draw, how, base, case.steps)
    elif how in file_edits:
        case.file_edit = how
        case.edit_line = draw(st.integers(1, 100))
        case.steps.append(f"file {how} at line {case.edit_line}")
    else:
        table = _table_edit(draw, how, table, case)
    for _ in range(draw(st.sampled_from([0, 0, 0, 1, 2, 3]))):
        table = _table_edit(draw, draw(st.sampled_from(TABLE_EDITS)), table, case)
    case.table = table
    return case


def _assert_issues(issues: list[Issue], source: str) -> None:
    for issue in issues:
        assert isinstance(issue, Issue)
        assert issue.source == source
        assert "\n" not in str(issue), str(issue)
        if issue.column is not None:
            assert f"column {issue.column!r}" in str(issue)
    if issues:
        assert_located([str(i) for i in issues], (source,))


def _check_validation(case: Case) -> None:
    """``validate_table`` and ``check_table`` return located one-line issues for any table
    (they never raise) and leave the table as it was."""
    before = case.table.copy(deep=True)
    d = case.descriptor
    problems = validate_table(
        case.table,
        source=SRC,
        n_fins=d.n_fins if d is not None else None,
        sample_rate=50.0,
        robot=d.name if d is not None else None,
    )
    _assert_issues(problems, SRC)
    if not problems:
        ranges = check_table(case.table, source=SRC, descriptor=d)
        _assert_issues(ranges.errors + ranges.warnings, SRC)
    pd.testing.assert_frame_equal(case.table, before, check_exact=True)


@settings(FUZZ, max_examples=TABLE_EXAMPLES[0])
@given(case=cases())
def test_validation_locates_every_problem_and_changes_nothing(case: Case) -> None:
    _check_validation(case)


@pytest.mark.slow
@settings(FUZZ, max_examples=TABLE_EXAMPLES[1])
@given(case=cases())
def test_validation_of_more_tables(case: Case) -> None:
    _check_validation(case)


def _write(case: Case, path: Path) -> pd.DataFrame | None:
    """Write the case's files as a lab would (no validation); the table that a reader must
    give back (``None`` if the table cannot be written in that format at all)."""
    expected = case.table
    if case.suffix == ".csv":
        case.table.to_csv(path, index=False)
        if case.file_edit is not None:
            _edit_text(path, case.file_edit, case.edit_line)
    else:
        written = _indexed(case.table, case.file_edit)
        if case.file_edit in ("frame", "time", "scattered") and written is not case.table:
            expected = written.reset_index()
        try:
            written.to_parquet(path, index=None if case.file_edit else False, engine="pyarrow")
        except (pa.ArrowException, ValueError, TypeError):
            return None
    side = sidecar_path(path)
    if isinstance(case.sidecar, dict):
        side.write_text(json.dumps(case.sidecar), encoding="utf-8")
    elif isinstance(case.sidecar, bytes):
        side.write_bytes(case.sidecar)
    elif isinstance(case.sidecar, str):
        side.write_text(case.sidecar, encoding="utf-8")
    return expected


def _indexed(table: pd.DataFrame, edit: str | None) -> pd.DataFrame:
    """The table with the index a Parquet file is to store."""
    n = len(table)
    if edit == "offset":
        return table.set_axis(pd.RangeIndex(10, 10 + n), axis=0)
    if edit == "frame":
        return table.set_axis(pd.RangeIndex(n, name="frame"), axis=0)
    if edit == "scattered":
        return table.set_axis(pd.Index(3 * np.arange(n) + 1), axis=0)
    if edit == "time" and [str(c) for c in table.columns].count("time") == 1:
        return table.set_index("time")
    return table


def _edit_text(path: Path, edit: str, at: int) -> None:
    lines = path.read_text(encoding="utf-8").splitlines()
    k = 1 + at % max(len(lines) - 1, 1)
    if edit == "crlf":
        text = "\r\n".join(lines) + "\r\n"
    elif edit == "blank":
        text = "\n".join([*lines[:k], "", *lines[k:]]) + "\n"
    elif k >= len(lines):
        return
    elif edit == "short":
        lines[k] = lines[k].rsplit(",", 1)[0]
        text = "\n".join(lines) + "\n"
    elif edit in ("long", "trailing"):
        lines[k] += ",0.5" if edit == "long" else ","
        text = "\n".join(lines) + "\n"
    else:
        text = "\n".join(lines)[: -1 - len(lines[-1]) // 2]
    path.write_text(text, encoding="utf-8")


def _expected(column: pd.Series, suffix: str) -> np.ndarray:
    """The values a reader must give back for a written column (a CSV holds text: the
    numbers that the strings of a text column spell)."""
    if suffix == ".csv" and not pd.api.types.is_numeric_dtype(column.dtype):
        return np.array([float(v) for v in column], dtype=np.float64)
    return column.to_numpy(dtype=np.float64, na_value=np.nan)


def _assert_read_as_written(case: Case, expected: pd.DataFrame, back: pd.DataFrame) -> None:
    assert [str(c) for c in back.columns] == [str(c) for c in expected.columns], case.steps
    assert len(back) == len(expected)
    assert isinstance(back.index, pd.RangeIndex) and back.index.start == 0
    for i, name in enumerate(back.columns):
        got = back.iloc[:, i].to_numpy(dtype=np.float64, na_value=np.nan)
        want = _expected(expected.iloc[:, i], case.suffix)
        assert np.array_equal(got, want, equal_nan=True), name
        assert np.array_equal(np.signbit(got), np.signbit(want)), name


def _check_reading(case: Case, folder: Path) -> None:
    """``read_recording`` gives back exactly what was written, or raises a
    :class:`~dadyn.errors.DadynError` whose every line names the table or its sidecar."""
    path = folder / f"run1{case.suffix}"
    expected = _write(case, path)
    if expected is None:
        return
    warnings: list[Issue] = []
    try:
        rec = read_recording(path, descriptor=case.descriptor, warnings=warnings)
    except DadynError as exc:
        lines = str(exc).splitlines()
        assert len(lines) == len(exc.issues), case.steps
        assert_located(lines, (str(path), str(sidecar_path(path))))
        return
    assert isinstance(case.sidecar, dict), case.steps
    assert case.file_edit in (None, "crlf", "blank", "offset", "time"), case.steps
    assert same(rec.meta.model_dump(), {"split": None, "provenance": {}} | case.sidecar)
    _assert_read_as_written(case, expected, rec.table)
    assert all(column_role(str(c)) is not None for c in rec.table.columns)
    if warnings:
        assert_located([str(w) for w in warnings], (str(path),))


@settings(FUZZ, max_examples=FILE_EXAMPLES[0])
@given(case=cases())
def test_reading_accepts_as_written_or_refuses_with_located_lines(
    case: Case, tmp_path_factory: pytest.TempPathFactory
) -> None:
    _check_reading(case, tmp_path_factory.mktemp("fuzz"))


@pytest.mark.slow
@settings(FUZZ, max_examples=FILE_EXAMPLES[1])
@given(case=cases())
def test_reading_more_tables(case: Case, tmp_path_factory: pytest.TempPathFactory) -> None:
    _check_reading(case, tmp_path_factory.mktemp("fuzz"))
