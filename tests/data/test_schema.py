"""The canonical columns as data."""

from __future__ import annotations

import re

import pytest

from dadyn.data.schema import (
    CLEAN_COLUMNS,
    DIAGNOSTIC_COLUMNS,
    FIN_FREQ_COLUMN,
    LABEL_COLUMNS,
    POSE_COLUMNS,
    SENSOR_COLUMNS,
    TRUTH_COLUMNS,
    UNITS,
    ColumnRole,
    column_role,
    column_unit,
    count_fins,
    fin_columns,
    fin_indices,
    known_columns,
    parse_fin_column,
)


def test_sensor_columns_follow_the_design() -> None:
    assert " ".join(SENSOR_COLUMNS) == (
        "time pressure roll pitch yaw gyro_x gyro_y gyro_z acc_x acc_y acc_z"
    )
    assert LABEL_COLUMNS == ("vx", "vy", "wz")
    assert POSE_COLUMNS == ("pose_x", "pose_y", "pose_yaw")
    assert TRUTH_COLUMNS == ("true_vx", "true_vy", "true_wz")
    assert CLEAN_COLUMNS == ("clean_vx", "clean_vy", "clean_wz")
    assert DIAGNOSTIC_COLUMNS == TRUTH_COLUMNS + CLEAN_COLUMNS


def test_fin_columns_shared_and_per_fin_frequency() -> None:
    assert fin_columns(2) == ["fin1_amp", "fin1_offset", "fin2_amp", "fin2_offset", "fin_freq"]
    assert fin_columns(2, per_fin_freq=True) == [
        "fin1_amp",
        "fin1_offset",
        "fin1_freq",
        "fin2_amp",
        "fin2_offset",
        "fin2_freq",
    ]
    with pytest.raises(ValueError, match=re.escape("n_fins must be at least 1, got 0")):
        fin_columns(0)


@pytest.mark.parametrize(
    ("columns", "expected"),
    [
        ([], 0),
        (["time", "pressure", "fin_freq"], 0),
        (fin_columns(4), 4),
        (fin_columns(3, per_fin_freq=True), 3),
        (["fin1_amp", "fin3_offset"], 3),
        (["fin12_amp"], 12),
        (["fin0_amp", "fin01_amp", "fin1_ampx", "xfin1_amp", "fin_1_amp"], 0),
    ],
)
def test_count_fins_is_the_highest_fin_index(columns: list[str], expected: int) -> None:
    assert count_fins(columns) == expected


def test_fin_indices_are_distinct_and_sorted() -> None:
    assert fin_indices(["fin3_amp", "fin1_offset", "fin3_freq", "fin1_amp", "time"]) == [1, 3]


def test_parse_fin_column() -> None:
    assert parse_fin_column("fin2_offset") == (2, "offset")
    assert parse_fin_column("fin10_freq") == (10, "freq")
    assert parse_fin_column("fin_freq") is None
    assert parse_fin_column("fin2_phase") is None


def test_every_known_column_has_a_role_and_a_unit() -> None:
    for per_fin in (False, True):
        columns = known_columns(4, per_fin_freq=per_fin)
        assert len(columns) == len(set(columns))
        for name in columns:
            assert column_role(name) is not None
            assert column_unit(name) in {"s", "Pa", "rad", "rad/s", "m/s²", "m", "m/s", "Hz"}
    assert set(UNITS) == {
        *SENSOR_COLUMNS,
        FIN_FREQ_COLUMN,
        *LABEL_COLUMNS,
        *POSE_COLUMNS,
        *DIAGNOSTIC_COLUMNS,
    }


@pytest.mark.parametrize(
    ("name", "unit"),
    [
        ("time", "s"),
        ("pressure", "Pa"),
        ("yaw", "rad"),
        ("gyro_z", "rad/s"),
        ("acc_x", "m/s²"),
        ("fin3_amp", "rad"),
        ("fin3_offset", "rad"),
        ("fin3_freq", "Hz"),
        ("fin_freq", "Hz"),
        ("vy", "m/s"),
        ("wz", "rad/s"),
        ("pose_x", "m"),
        ("pose_yaw", "rad"),
        ("true_wz", "rad/s"),
        ("clean_vx", "m/s"),
        ("clean_wz", "rad/s"),
    ],
)
def test_units(name: str, unit: str) -> None:
    assert column_unit(name) == unit


def test_unknown_column_has_no_unit() -> None:
    with pytest.raises(KeyError, match=re.escape("unknown column 'speed'")):
        column_unit("speed")
    assert column_role("speed") is None


def test_roles_decide_where_nan_is_allowed() -> None:
    assert column_role("gyro_x") is ColumnRole.SENSOR
    assert column_role("fin2_amp") is ColumnRole.FIN
    assert column_role("fin2_freq") is ColumnRole.FREQUENCY
    assert column_role("fin_freq") is ColumnRole.FREQUENCY
    assert column_role("true_vx") is ColumnRole.DIAGNOSTIC
    assert column_role("clean_wz") is ColumnRole.DIAGNOSTIC
    nan_ok = {role for role in ColumnRole if role.may_be_nan}
    assert nan_ok == {ColumnRole.LABEL, ColumnRole.POSE, ColumnRole.DIAGNOSTIC}
