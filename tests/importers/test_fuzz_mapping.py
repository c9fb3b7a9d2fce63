"""Fuzzing import mappings and lab logs: a bad mapping or log is refused with one located line
per problem, never another exception; an accepted mapping holds exactly the values written.

Mappings start from the lab's and the bag's (:mod:`tests.importers.factory`) and get drawn
changes: values of every TOML type where another is expected (strings, numbers, booleans,
NaN/inf, dates, arrays, tables), unknown keys, unknown units, unknown or missing columns,
keys dropped. Imports change the log too: columns missing or renamed, strings and NaN/±inf
cells, huge values, time going back.
"""

from __future__ import annotations

import datetime as dt
import json
import math
import tomllib
from typing import Any

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dadyn.data.io import read_recording
from dadyn.errors import DadynError
from dadyn.importers import import_log
from dadyn.importers.mapping import ImportMapping, SourceKind, parse_mapping
from tests.data.fuzzing import FUZZ, assert_located, same
from tests.importers.factory import BAG_MAPPING, LAB_MAPPING, lab_log

MAPPING_EXAMPLES = (500, 1000)
"""Mappings parsed by ``make test-fast`` and, on top, by ``make test`` (slow)."""
IMPORT_EXAMPLES = 150
"""Imports of a changed log with a changed mapping (slow)."""
SOURCE = "maps/lab.toml"
BASES: dict[SourceKind, dict[str, Any]] = {
    "tabular": tomllib.loads(LAB_MAPPING),
    "rosbag": tomllib.loads(BAG_MAPPING),
}
UNITS = ["deg", "degree", "rad/s", "deg/s", "bar", "Pa", "g", "m/s^2", "ms", "", "DEG", "kph"]
NAMES = [
    "a\nb",
    "gyro x",
    "",
    "ü",
    "gyro-x",
    "fin5_amp",
    "fin0_amp",
    "fin1_freq",
    "time",
    "foo",
    "Roll",
]
KEYS = ["frm", "unit2", "colums", "scale", "sampel_rate", "value", "topic", "x"]
TOML_VALUES = st.recursive(
    st.booleans()
    | st.integers(min_value=-(2**63), max_value=2**63 - 1)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=6)
    | st.sampled_from(UNITS + NAMES)
    | st.dates()
    | st.datetimes(timezones=st.none() | st.just(dt.UTC)),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner, max_size=2)
    ),
    max_leaves=4,
)


def toml_value(value: Any) -> str:
    """A TOML literal (inline tables for tables) of a Python value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return (
            "nan"
            if math.isnan(value)
            else ("inf" if value > 0 else "-inf")
            if math.isinf(value)
            else repr(value)
        )
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, dt.date):
        return value.isoformat().replace("+00:00", "Z")
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def toml_text(data: dict[str, Any]) -> str:
    return "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in data.items())


def _paths(data: Any, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every key path of nested tables."""
    if not isinstance(data, dict):
        return []
    out = []
    for key, value in data.items():
        out.append((*prefix, key))
        out += _paths(value, (*prefix, key))
    return out


def _parent(data: dict[str, Any], path: tuple[str, ...]) -> dict[str, Any]:
    for key in path[:-1]:
        data = data[key]
    return data


def _copy(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _copy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_copy(v) for v in data]
    return data


def _retyped(value: Any) -> Any:
    """The value as another TOML type that a lax parser would take for it: ``true`` for 1,
    ``1`` for ``true``, ``"50.0"`` for 50.0."""
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, int | float):
        return str(value) if value != 1 else True
    if isinstance(value, str):
        return [value]
    return value


@st.composite
def mappings(draw: st.DrawFn) -> tuple[SourceKind, dict[str, Any], list[str]]:
    """A mapping (as data) of the lab's or the bag's, after one to three drawn changes."""
    kind: SourceKind = draw(st.sampled_from(["tabular", "tabular", "tabular", "rosbag"]))
    data = _copy(BASES[kind])
    steps: list[str] = []
    for _ in range(draw(st.integers(0, 3))):
        paths = _paths(data)
        how = draw(st.sampled_from(["value", "retype", "drop", "key", "unit", "name", "none"]))
        path = draw(st.sampled_from(paths)) if paths else ("robot",)
        parent = _parent(data, path)
        if how == "value":
            parent[path[-1]] = draw(TOML_VALUES)
        elif how == "retype":
            parent[path[-1]] = _retyped(parent[path[-1]])
        elif how == "drop":
            parent.pop(path[-1], None)
        elif how == "key":
            target = parent if draw(st.booleans()) else data
            target[draw(st.sampled_from(KEYS))] = draw(TOML_VALUES)
        elif how == "unit" and "columns" in data and isinstance(data["columns"], dict):
            column = draw(st.sampled_from(sorted(data["columns"]) or ["roll"]))
            data["columns"][column] = {"from": "x", "unit": draw(st.sampled_from(UNITS))}
        elif how == "name" and "columns" in data and isinstance(data["columns"], dict):
            data["columns"][draw(st.sampled_from(NAMES))] = draw(st.sampled_from(["gx", "nope"]))
        steps.append(f"{how} {'.'.join(path)}")
    return kind, data, steps


def _given(data: Any, model: Any) -> bool:
    """Whether every value written is in the parsed mapping, as written (``model`` is its
    dump by alias); the ``columns`` shorthand ``roll = "gx"`` is ``{from = "gx"}``."""
    if isinstance(data, dict):
        if not isinstance(model, dict):
            return False
        return all(k in model and _given(v, model[k]) for k, v in data.items())
    return same(data, model)


def _check_mapping(drawn: tuple[SourceKind, dict[str, Any], list[str]], check: bool) -> None:
    """``parse_mapping`` keeps every value as written (no ``true`` read as 1.0, no ``"50"``
    as 50), or raises a :class:`~dadyn.errors.DadynError` whose lines name the mapping."""
    kind, data, steps = drawn
    text = toml_text(data)
    try:
        mapping = parse_mapping(text, source=SOURCE, kind=kind if check else None)
    except DadynError as exc:
        lines = str(exc).splitlines()
        assert len(lines) == len(exc.issues), steps
        assert_located(lines, (SOURCE,))
        return
    assert isinstance(mapping, ImportMapping)
    written = _copy(data)
    if isinstance(written.get("columns"), dict):
        written["columns"] = {
            k: {"from": v} if isinstance(v, str) else v for k, v in written["columns"].items()
        }
    if kind == "rosbag" and check:
        written.get("rosbag", {}).pop("types", None)
    assert _given(written, mapping.model_dump(by_alias=True)), steps


CHECKS = st.sampled_from([True, True, True, False])
"""Whether a mapping is checked for its kind of import (else for its structure only)."""


@settings(FUZZ, max_examples=MAPPING_EXAMPLES[0])
@given(drawn=mappings(), check=CHECKS)
def test_a_mapping_is_parsed_as_written_or_refused_with_located_lines(
    drawn: tuple[SourceKind, dict[str, Any], list[str]], check: bool
) -> None:
    _check_mapping(drawn, check)


@pytest.mark.slow
@settings(FUZZ, max_examples=MAPPING_EXAMPLES[1])
@given(drawn=mappings(), check=CHECKS)
def test_more_mappings(drawn: tuple[SourceKind, dict[str, Any], list[str]], check: bool) -> None:
    _check_mapping(drawn, check)


def _log_edit(draw: st.DrawFn, log: pd.DataFrame, steps: list[str]) -> pd.DataFrame:
    column = draw(st.sampled_from(list(log.columns)))
    how = draw(st.sampled_from(["drop", "rename", "cell", "strings", "back", "burst", "none"]))
    steps.append(f"log {how} {column}")
    log = log.copy()
    if how == "drop":
        return log.drop(columns=column)
    if how == "rename":
        return log.rename(columns={column: column.upper()})
    row = draw(st.integers(0, len(log) - 1))
    if how == "cell":
        log.loc[row, column] = draw(st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300]))
    elif how == "strings":
        log[column] = log[column].astype(object)
        log.loc[row, column] = draw(st.sampled_from(["abc", "1,5", "--", "true"]))
    elif how == "back" and column == "t_ms":
        log.loc[row, column] = log.loc[row, column] - 500.0
    elif how == "burst":
        log.loc[row : row + 40, column] = math.nan
    return log


@pytest.mark.slow
@settings(FUZZ, max_examples=IMPORT_EXAMPLES)
@given(drawn=mappings(), data=st.data())
def test_an_import_writes_a_valid_recording_or_is_refused_with_located_lines(
    drawn: tuple[SourceKind, dict[str, Any], list[str]],
    data: st.DataObject,
    tmp_path_factory: pytest.TempPathFactory,
) -> None:
    """``import_log`` of a (changed) lab log with a (changed) mapping writes a recording that
    reads back valid, or raises a :class:`~dadyn.errors.DadynError` naming the files."""
    kind, mapping_data, steps = drawn
    if kind != "tabular":
        mapping_data = _copy(BASES["tabular"])
    folder = tmp_path_factory.mktemp("import")
    log = lab_log(n=400)
    for _ in range(data.draw(st.integers(0, 2))):
        log = _log_edit(data.draw, log, steps)
    suffix = data.draw(st.sampled_from(["csv", "parquet"]))
    if log.dtypes.eq(object).any():
        suffix = "csv"
    source = folder / f"lab.{suffix}"
    if suffix == "csv":
        log.to_csv(source, index=False)
    else:
        log.to_parquet(source, index=False)
    mapping = folder / "map.toml"
    mapping.write_text(toml_text(mapping_data), encoding="utf-8")
    out = folder / "out"
    try:
        result = import_log(suffix, source, mapping, out, table_format="csv")
    except DadynError as exc:
        assert_located(str(exc).splitlines(), (str(source), str(mapping), str(out)))
        return
    back = read_recording(result.path)
    pd.testing.assert_frame_equal(back.table, result.recording.table, check_exact=True)
    assert np.isfinite(back.table["time"]).all(), steps
