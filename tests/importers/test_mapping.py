"""The mapping: strict TOML, errors at their key path, units that fit the column."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dadyn.importers.errors import MappingError
from dadyn.importers.mapping import load_mapping, parse_mapping
from dadyn.importers.tabular import si_values
from dadyn.importers.units import unit_factor
from tests.importers.factory import BAG_MAPPING, LAB_MAPPING


def _error(text: str, kind: str = "tabular") -> str:
    with pytest.raises(MappingError) as info:
        parse_mapping(text, source="m.toml", kind=kind)  # type: ignore[arg-type]
    return str(info.value)


def test_the_lab_mapping_parses() -> None:
    mapping = parse_mapping(LAB_MAPPING, source="m.toml", kind="tabular")
    assert mapping.sample_rate == 50.0 and mapping.time.unit == "ms"
    assert mapping.columns["fin_freq"].source == "freq_hz"
    assert mapping.columns["roll"].unit == "deg"
    assert mapping.outputs("tabular")["pressure"] == "columns.pressure"


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "roll = { from",
            "roll = { frm",
            "m.toml: columns.roll.frm: Extra inputs are not permitted (did you mean 'from'?)",
        ),
        (
            'unit = "deg" }\npitch',
            'unit = "degree" }\npitch',
            "m.toml: columns.roll.unit: 'degree' is not an angle unit; use one of: rad, deg, "
            "mrad (for roll)",
        ),
        (
            'fin_freq = "freq_hz"',
            "",
            "m.toml: (top level): no source for the required column(s): fin_freq (or "
            "fin{i}_freq for every fin)",
        ),
        (
            "sample_rate = 50.0",
            "sample_rate = -5",
            "m.toml: sample_rate: Input should be greater than 0 (got -5)",
        ),
        (
            'pressure = { from = "depth_m", convert = "depth_to_pressure" }',
            'pressure = { topic = "/p", field = "data" }',
            "m.toml: columns.pressure.topic: a CSV or Parquet log has no topics; give 'from' "
            "= column",
        ),
        (
            'fin_freq = "freq_hz"',
            'fin_freq = { from = "freq_hz", value = 1.0 }',
            "m.toml: columns.fin_freq: give exactly one of 'from' (a column), 'topic' with "
            "'field' (a ROS message field) or 'value' (a constant)",
        ),
        (
            'gyro_x = { from = "gx", unit = "deg/s" }',
            'gyro_x = { from = "gx", convert = "depth_to_pressure" }',
            "m.toml: columns.gyro_x.convert: depth_to_pressure gives the 'pressure' column only",
        ),
        (
            'pose_y = "cam_y"',
            "",
            "m.toml: (top level): poses need all of pose_x, pose_y, pose_yaw; map pose_y",
        ),
        (
            'unit = "ms"',
            'unit = "msec"',
            "m.toml: time.unit: 'msec' is not a time unit; use one of: s, ms, us, µs, ns",
        ),
    ],
    ids=[
        "extra-key",
        "bad-unit",
        "missing-column",
        "range",
        "topic",
        "two-sources",
        "convert",
        "poses",
        "time-unit",
    ],
)
def test_bad_mappings_are_located(old: str, new: str, message: str) -> None:
    assert old in LAB_MAPPING
    assert _error(LAB_MAPPING.replace(old, new, 1)) == message


def test_an_unknown_canonical_column_gets_a_close_name() -> None:
    assert _error(LAB_MAPPING.replace("gyro_z =", "gyro_Z =", 1)).splitlines() == [
        "m.toml: columns.gyro_Z: 'gyro_Z' is not a canonical column (did you mean 'gyro_z'?)",
        "m.toml: (top level): no source for the required column(s): gyro_z",
    ]


def test_not_toml() -> None:
    assert _error(LAB_MAPPING.replace("sample_rate = 50.0", "sample_rate = ")) == (
        "m.toml: not valid TOML: Invalid value (at line 3, column 15)"
    )


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('gravity = "included"', "", "m.toml: rosbag.imu.gravity: Field required"),
        (
            'frame = "flu"',
            'frame = "ned"',
            "m.toml: rosbag.imu.frame: Input should be 'flu' or 'frd' (got 'ned')",
        ),
        (
            '"fin1_amp", "fin1_offset"',
            '"fin1_amp", "fin1_ofset"',
            "m.toml: rosbag.fins.layout[1]: 'fin1_ofset' is not a fin column (fin{i}_amp, "
            "fin{i}_offset, fin_freq) (did you mean 'fin1_offset'?)\n"
            "m.toml: (top level): no source for the required column(s): fin1_offset",
        ),
    ],
    ids=["gravity-required", "frame", "layout"],
)
def test_bad_rosbag_mappings_are_located(old: str, new: str, message: str) -> None:
    assert old in BAG_MAPPING
    assert _error(BAG_MAPPING.replace(old, new, 1), "rosbag") == message


def test_a_column_given_twice_in_a_bag_mapping() -> None:
    text = BAG_MAPPING + '\n[columns]\nroll = { topic = "/x", field = "data" }\n'
    assert _error(text, "rosbag") == (
        "m.toml: columns.roll: 'roll' is also given by rosbag.imu; keep one"
    )


def test_custom_types_come_from_text_or_a_msg_file(tmp_path: Path) -> None:
    (tmp_path / "Fin.msg").write_text("float64[] amplitude\nfloat64 frequency\n")
    (tmp_path / "m.toml").write_text(
        BAG_MAPPING + '\n[rosbag.types]\n"lab_msgs/Fin" = "Fin.msg"\n"lab_msgs/Bad" = "foo"\n'
    )
    with pytest.raises(MappingError) as info:
        load_mapping(tmp_path / "m.toml", "rosbag")
    [issue] = info.value.issues
    assert issue.where == "rosbag.types.'lab_msgs/Bad'"
    assert issue.message == "not a valid .msg definition: Could not parse:"
    (tmp_path / "m.toml").write_text(BAG_MAPPING + '\n[rosbag.types]\n"lab_msgs/Fin" = "Fin.msg"\n')
    mapping = load_mapping(tmp_path / "m.toml", "rosbag")
    assert mapping.rosbag is not None
    assert mapping.rosbag.types == {"lab_msgs/msg/Fin": "float64[] amplitude\nfloat64 frequency\n"}


def test_a_missing_mapping_file(tmp_path: Path) -> None:
    with pytest.raises(MappingError) as info:
        load_mapping(tmp_path / "none.toml")
    assert str(info.value) == (
        f"{tmp_path / 'none.toml'}: cannot read the mapping: No such file or directory"
    )


def test_conversions_to_si() -> None:
    mapping = parse_mapping(
        LAB_MAPPING.replace(
            'pressure = { from = "depth_m", convert = "depth_to_pressure" }',
            'pressure = { from = "depth_cm", unit = "cm", convert = "depth_to_pressure", '
            "water_density = 1025.0 }",
        ).replace(
            'gyro_z = { from = "gz", unit = "deg/s" }',
            'gyro_z = { from = "gz", scale = 0.001, offset = -2.0, unit = "deg/s" }',
        ),
        source="m.toml",
        kind="tabular",
    )
    raw = np.array([0.0, 150.0])
    assert si_values("pressure", mapping.columns["pressure"], raw) == pytest.approx(
        [101_325.0, 101_325.0 + 1025.0 * 9.80665 * 1.5]
    )
    assert si_values("roll", mapping.columns["roll"], np.array([180.0])) == pytest.approx([math.pi])
    assert si_values("acc_x", mapping.columns["acc_x"], np.array([1.0])) == pytest.approx([9.80665])
    assert si_values("gyro_z", mapping.columns["gyro_z"], np.array([3000.0])) == pytest.approx(
        [math.radians(1.0)]
    )
    assert unit_factor("Pa", "mbar") == 100.0


def test_a_key_that_is_not_a_bare_toml_key_is_quoted_on_one_line() -> None:
    """Found by tests/importers/test_fuzz_mapping.py: a key with a line break in it broke the
    message into two lines, the second naming no file."""
    text = LAB_MAPPING.replace("[columns]", '[columns]\n"a\\nb" = "gx"')
    assert _error(text) == "m.toml: columns.\"a\\nb\": 'a\\nb' is not a canonical column"
    text = LAB_MAPPING.replace('roll = { from = "roll_deg"', 'roll = { "fr om" = 1, from = "x"')
    assert _error(text) == (
        "m.toml: columns.roll.\"fr om\": Extra inputs are not permitted (did you mean 'from'?)"
    )


def test_a_value_of_another_toml_type_is_refused_not_converted() -> None:
    """Found by tests/importers/test_fuzz_mapping.py: ``sample_rate = "50.0"`` was read as
    50 Hz, ``degrees = 1`` as true and ``median_window = true`` as 1."""
    text = LAB_MAPPING.replace("sample_rate = 50.0", 'sample_rate = "50.0"')
    assert _error(text) == "m.toml: sample_rate: Input should be a valid number (got '50.0')"
    text = LAB_MAPPING + "\n[checks]\ndegrees = 1\n[labels]\nmedian_window = true\nmax_gap = 1\n"
    assert _error(text).splitlines() == [
        "m.toml: labels.median_window: Input should be a valid integer (got True)",
        "m.toml: checks.degrees: Input should be a valid boolean (got 1)",
    ]
