"""Validation of canonical tables: every problem, with its exact message."""

from __future__ import annotations

import pickle
import re

import numpy as np
import pandas as pd
import pytest

from dadyn.data.recording import Recording, RecordingMeta
from dadyn.data.schema import SENSOR_COLUMNS, fin_columns
from dadyn.data.validate import RecordingError, validate_recording, validate_table
from dadyn.errors import DadynError, Issue
from dadyn_ucat import UCAT_DESCRIPTOR

from .factory import canonical_recording, canonical_table

SRC = "runs/a.csv"


def messages(table: pd.DataFrame, **kwargs: object) -> list[str]:
    return [str(p) for p in validate_table(table, source=SRC, **kwargs)]  # type: ignore[arg-type]


@pytest.mark.parametrize("per_fin_freq", [False, True])
@pytest.mark.parametrize("optional", [False, True])
def test_a_canonical_table_has_no_problems(per_fin_freq: bool, optional: bool) -> None:
    table = canonical_table(
        n_fins=4, per_fin_freq=per_fin_freq, labels=optional, poses=optional, sample_rate=50.0
    )
    if optional:
        assert table["vx"].isna().any()
        assert table["pose_yaw"].isna().any()
        table["true_vx"] = table["true_vy"] = table["true_wz"] = 0.25
    assert validate_table(table, source=SRC, n_fins=4, sample_rate=50.0, robot="ucat") == []


def test_integer_columns_are_numeric() -> None:
    table = canonical_table()
    table["pressure"] = np.arange(len(table), dtype=np.int64)
    assert validate_table(table, source=SRC) == []


def test_issue_str_names_source_column_row_and_place() -> None:
    assert (
        str(
            Issue(
                "runs/a.csv",
                None,
                "time does not increase (12.34 after 12.36)",
                column="time",
                row=17,
            )
        )
        == "runs/a.csv: column 'time', row 17: time does not increase (12.34 after 12.36)"
    )
    assert str(Issue("a.csv", None, "m", column="vx")) == "a.csv: column 'vx': m"
    assert str(Issue("a.csv", None, "m", row=3)) == "a.csv: row 3: m"
    assert str(Issue("a.csv", None, "m")) == "a.csv: m"
    assert str(Issue("m.toml", "columns.roll.unit", "m")) == "m.toml: columns.roll.unit: m"
    assert str(Issue("a.csv", "rows 2–5", "m", column="gx")) == "a.csv: column 'gx', rows 2–5: m"


def test_recording_error_lists_every_issue_one_per_line() -> None:
    problems = [
        Issue("a.csv", None, "first", column="time", row=1),
        Issue("a.json", None, "second"),
    ]
    error = RecordingError(problems + problems[:1])
    assert isinstance(error, DadynError) and isinstance(error, ValueError)
    assert error.issues == tuple(problems)
    assert str(error) == "a.csv: column 'time', row 1: first\na.json: second"
    assert str(RecordingError(problems[1])) == "a.json: second"
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is RecordingError
    assert copy.issues == error.issues
    assert str(copy) == str(error)
    with pytest.raises(ValueError, match=re.escape("RecordingError needs at least one issue")):
        RecordingError([])


def test_an_error_given_a_message_has_no_issues_and_pickles() -> None:
    error = DadynError("robots 'a' and 'b' have different features")
    assert error.issues == ()
    copy = pickle.loads(pickle.dumps(error))
    assert str(copy) == str(error) and copy.issues == ()


@pytest.mark.parametrize("name", SENSOR_COLUMNS)
def test_missing_sensor_column(name: str) -> None:
    table = canonical_table().drop(columns=[name])
    assert messages(table) == [f"{SRC}: column {name!r}: required column is missing"]


def test_unknown_columns_are_listed_with_a_suggestion() -> None:
    table = canonical_table()
    table["bogus"] = 1.0
    table["Pressure"] = 1.0
    table["fin1_ampl"] = 1.0
    assert messages(table) == [
        f"{SRC}: column 'bogus': unknown column",
        f"{SRC}: column 'Pressure': unknown column (did you mean 'pressure'?)",
        f"{SRC}: column 'fin1_ampl': unknown column (did you mean 'fin1_amp'?)",
    ]


def test_non_string_column_names_are_unknown() -> None:
    table = canonical_table()
    table[0] = 1.0
    assert messages(table) == [f"{SRC}: column '0': unknown column"]


def test_duplicated_column() -> None:
    table = canonical_table()
    table = pd.concat([table, table[["gyro_x"]]], axis=1)
    assert messages(table) == [
        f"{SRC}: column 'gyro_x': appears 2 times; each column must appear once"
    ]


def test_time_must_increase_strictly_first_offending_row() -> None:
    table = canonical_table(n_rows=30)
    time = np.round(12.0 + 0.02 * np.arange(30), 10)
    time[[17, 18]] = time[[18, 17]]
    table["time"] = time
    assert messages(table) == [
        f"{SRC}: column 'time', row 18: time does not increase (12.34 after 12.36)"
    ]


def test_repeated_time_is_not_an_increase_and_all_offenders_are_counted() -> None:
    table = canonical_table(n_rows=30)
    time = table["time"].to_numpy().copy()
    time[5] = time[4]
    time[20] = time[19]
    time[25] = time[0]
    table["time"] = time
    assert messages(table) == [
        f"{SRC}: column 'time', row 5: time does not increase "
        f"({float(time[5])!r} after {float(time[4])!r}); 3 such rows in all"
    ]


def test_row_numbers_are_positions_not_index_labels() -> None:
    table = canonical_table(n_rows=10)
    table.index = pd.Index(range(100, 110))
    table.loc[103, "gyro_z"] = np.nan
    assert messages(table) == [
        f"{SRC}: column 'gyro_z', row 3: nan in a sensor column (the only non-finite row)"
    ]


def test_non_numeric_column_names_dtype_and_example() -> None:
    table = canonical_table()
    values = table["pressure"].astype(object)
    values[7] = "n/a"
    values[9] = "oops"
    table["pressure"] = values
    assert messages(table) == [
        f"{SRC}: column 'pressure', row 7: dtype is object, not numeric (value 'n/a')"
    ]


def test_numeric_looking_text_is_still_not_numeric() -> None:
    table = canonical_table(n_rows=5)
    table["roll"] = pd.Series(["0.1", "0.2", "0.3", "0.4", "0.5"], dtype="string")
    assert messages(table) == [
        f"{SRC}: column 'roll', row 0: dtype is {table['roll'].dtype}, not numeric (value '0.1')"
    ]


def test_bool_and_complex_are_not_numeric() -> None:
    table = canonical_table(n_rows=5)
    table["fin1_amp"] = [False, True, True, True, True]
    table["vx"] = np.ones(5, dtype=complex)
    assert messages(table) == [
        f"{SRC}: column 'fin1_amp', row 0: dtype is bool, not numeric (value False)",
        f"{SRC}: column 'vx', row 0: dtype is complex128, not numeric (value (1+0j))",
    ]


def test_nan_in_sensor_column_gives_first_row_and_count() -> None:
    table = canonical_table()
    table.loc[[17, 20, 33], "gyro_x"] = np.nan
    assert messages(table) == [
        f"{SRC}: column 'gyro_x', row 17: nan in a sensor column (the first of 3 non-finite rows)"
    ]


def test_inf_in_fin_and_frequency_columns() -> None:
    table = canonical_table()
    table.loc[4, "fin2_offset"] = -np.inf
    table.loc[[8, 9], "fin_freq"] = np.nan
    assert messages(table) == [
        f"{SRC}: column 'fin2_offset', row 4: -inf in a fin column (the only non-finite row)",
        f"{SRC}: column 'fin_freq', row 8: nan in a frequency column "
        "(the first of 2 non-finite rows)",
    ]


def test_labels_and_poses_may_be_nan_but_not_infinite() -> None:
    table = canonical_table()
    table["vx"] = np.nan
    table["pose_x"] = np.nan
    assert messages(table) == []
    table.loc[[6, 11], "wz"] = np.inf
    table.loc[2, "pose_yaw"] = -np.inf
    table["true_vy"] = 0.0
    table.loc[0, "true_vy"] = np.inf
    assert messages(table) == [
        f"{SRC}: column 'wz', row 6: inf in a label column "
        "(the first of 2 infinite rows; labels may be NaN, never infinite)",
        f"{SRC}: column 'pose_yaw', row 2: -inf in a pose column "
        "(the only infinite row; poses may be NaN, never infinite)",
        f"{SRC}: column 'true_vy', row 0: inf in a diagnostic column "
        "(the only infinite row; diagnostics may be NaN, never infinite)",
    ]


def test_fin_count_disagreeing_with_the_robot() -> None:
    table = canonical_table(n_fins=3)
    assert messages(table, n_fins=4, robot="ucat") == [
        f"{SRC}: has 3 fins (fin1..fin3), robot 'ucat' has 4"
    ]
    assert messages(canonical_table(n_fins=1), n_fins=4) == [
        f"{SRC}: has 1 fin (fin1), the robot has 4"
    ]
    assert messages(table, n_fins=3) == []


@pytest.mark.parametrize(
    ("dropped", "expected"),
    [
        (
            ["fin2_offset", "fin3_amp"],
            [
                "'fin2_offset': required column is missing (fin2_amp is present without it)",
                "'fin3_amp': required column is missing (fin3_offset is present without it)",
            ],
        ),
        (
            ["fin2_amp", "fin2_offset"],
            [
                "'fin2_amp': required column is missing (fins are numbered 1..3 without gaps)",
                "'fin2_offset': required column is missing (fins are numbered 1..3 without gaps)",
            ],
        ),
    ],
    ids=["amp-or-offset-alone", "gap"],
)
def test_fin_columns_come_in_pairs_without_gaps(dropped: list[str], expected: list[str]) -> None:
    table = canonical_table(n_fins=3).drop(columns=dropped)
    assert messages(table, n_fins=3) == [f"{SRC}: column {m}" for m in expected]


def test_no_fin_columns() -> None:
    table = canonical_table(n_fins=2)
    table = table.drop(columns=[c for c in table.columns if c.startswith("fin")])
    table["fin_freq"] = 1.0
    assert messages(table, n_fins=2) == [
        f"{SRC}: no fin columns (expected fin1_amp, fin1_offset, fin2_amp, fin2_offset)"
    ]
    assert messages(table) == [
        f"{SRC}: no fin columns (expected fin{{i}}_amp and fin{{i}}_offset for each fin i = 1..n)"
    ]


def test_frequency_must_be_present_in_one_form() -> None:
    table = canonical_table(n_fins=2).drop(columns=["fin_freq"])
    assert messages(table) == [
        f"{SRC}: column 'fin_freq': required column is missing "
        "(give fin_freq, or fin{i}_freq for every fin)"
    ]


def test_both_frequency_forms_are_ambiguous() -> None:
    table = canonical_table(n_fins=2, per_fin_freq=True)
    table["fin_freq"] = 1.0
    assert messages(table) == [
        f"{SRC}: column 'fin_freq': both fin_freq and per-fin frequencies "
        "(fin1_freq, fin2_freq); give one form"
    ]


def test_per_fin_frequency_for_every_fin() -> None:
    table = canonical_table(n_fins=3, per_fin_freq=True).drop(columns=["fin2_freq"])
    assert messages(table) == [
        f"{SRC}: column 'fin2_freq': required column is missing "
        "(per-fin frequencies need fin{i}_freq for every fin)"
    ]


def test_sample_rate_reports_the_rate_found() -> None:
    table = canonical_table(sample_rate=100.0)
    assert messages(table, sample_rate=50.0) == [
        f"{SRC}: column 'time': median time step 0.01 s (100 Hz) does not match the sample "
        "rate 50 Hz (tolerance 1 %)"
    ]


@pytest.mark.parametrize(("actual", "ok"), [(50.4, True), (49.6, True), (50.6, False)])
def test_sample_rate_tolerance_is_one_percent(actual: float, ok: bool) -> None:
    table = canonical_table(sample_rate=actual)
    assert (validate_table(table, source=SRC, sample_rate=50.0) == []) is ok


def test_sample_rate_uses_the_median_step() -> None:
    table = canonical_table(n_rows=50, sample_rate=50.0)
    time = table["time"].to_numpy().copy()
    time[30:] += 2.0
    table["time"] = time
    assert messages(table, sample_rate=50.0) == []


def test_empty_table() -> None:
    table = canonical_table().iloc[:0]
    assert messages(table, sample_rate=50.0) == [f"{SRC}: the table has no rows"]


def test_a_one_row_table_is_refused() -> None:
    table = canonical_table().iloc[:1]
    assert messages(table, sample_rate=50.0) == [
        f"{SRC}: the table has 1 row; a recording needs at least 2 (one time step)"
    ]
    assert messages(canonical_table().iloc[:2], sample_rate=50.0) == []


def test_problems_are_all_reported_together() -> None:
    table = canonical_table(n_fins=3).drop(columns=["pressure", "fin_freq"])
    table["extra"] = 0.0
    table.loc[2, "acc_z"] = np.nan
    assert messages(table, n_fins=4, robot="ucat") == [
        f"{SRC}: column 'extra': unknown column",
        f"{SRC}: column 'pressure': required column is missing",
        f"{SRC}: column 'fin_freq': required column is missing "
        "(give fin_freq, or fin{i}_freq for every fin)",
        f"{SRC}: has 3 fins (fin1..fin3), robot 'ucat' has 4",
        f"{SRC}: column 'acc_z', row 2: nan in a sensor column (the only non-finite row)",
    ]


def test_invalid_arguments() -> None:
    table = canonical_table()
    with pytest.raises(ValueError, match=re.escape("n_fins must be at least 1, got 0")):
        validate_table(table, source=SRC, n_fins=0)
    with pytest.raises(
        ValueError, match=re.escape("sample_rate must be a positive number of Hz, got -5.0")
    ):
        validate_table(table, source=SRC, sample_rate=-5.0)
    with pytest.raises(
        TypeError, match=re.escape("validate_table expects a pandas DataFrame, got dict")
    ):
        validate_table({"time": [0.0]}, source=SRC)  # type: ignore[arg-type]


def test_validate_recording_checks_the_descriptor() -> None:
    rec = canonical_recording(n_fins=3, sample_rate=100.0)
    problems = validate_recording(
        rec, source="d/r.csv", descriptor=UCAT_DESCRIPTOR, sidecar="d/r.json"
    )
    assert [str(p) for p in problems] == [
        "d/r.csv: has 3 fins (fin1..fin3), robot 'ucat' has 4",
        "d/r.json: field 'sample_rate' is 100 Hz, robot 'ucat' records at 50 Hz",
    ]
    assert validate_recording(canonical_recording(), source="x", descriptor=UCAT_DESCRIPTOR) == []


def test_validate_recording_checks_the_table_against_the_sidecar_rate() -> None:
    meta = RecordingMeta(robot="ucat", recording_id="r", sample_rate=25.0)
    rec = Recording(meta=meta, table=canonical_table(sample_rate=50.0))
    assert [str(p) for p in validate_recording(rec, source="r.csv")] == [
        "r.csv: column 'time': median time step 0.02 s (50 Hz) does not match the sample rate "
        "25 Hz (tolerance 1 %)"
    ]


def test_validate_recording_rejects_an_empty_id() -> None:
    meta = RecordingMeta(robot="ucat", recording_id="  ", sample_rate=50.0)
    rec = Recording(meta=meta, table=canonical_table())
    assert [str(p) for p in validate_recording(rec, source="r.csv", sidecar="r.json")] == [
        "r.json: field 'recording_id' is empty"
    ]


def test_fin_columns_match_the_factory() -> None:
    table = canonical_table(n_fins=4)
    assert [c for c in table.columns if c.startswith("fin")] == fin_columns(4)


@pytest.mark.parametrize("column", ["true_vx", "clean_vx", "clean_wz"])
def test_diagnostics_follow_the_label_nan_rule(column: str) -> None:
    """A burst of NaN in a truth or clean-label column is allowed, as in a label column; an
    infinite value is refused with the label's message, the role's name swapped."""
    table = canonical_table()
    table[column] = 0.05
    table.loc[10:29, column] = np.nan
    assert messages(table) == []
    label = "wz" if column.endswith("wz") else "vx"
    table.loc[[3, 5], [label, column]] = np.inf
    expected = [
        f"{SRC}: column {name!r}, row 3: inf in a {role} column (the first of 2 infinite rows; "
        f"{role}s may be NaN, never infinite)"
        for name, role in ((label, "label"), (column, "diagnostic"))
    ]
    assert messages(table) == expected
