"""Bad input: each case is refused (or counted and warned about) with a message that names the
file and the place."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dadyn.importers import ImportResult, SourceError, import_log
from dadyn.registry import PluginLoadError, registry
from tests.importers.factory import LAB_MAPPING, lab_log


def _write(lab: Path, name: str, frame: pd.DataFrame, fmt: str = "csv") -> Path:
    path = lab / f"{name}.{fmt}"
    if fmt == "csv":
        frame.to_csv(path, index=False)
    else:
        frame.to_parquet(path, index=False)
    return path


def _mapping(lab: Path, text: str) -> Path:
    path = lab / "custom.toml"
    path.write_text(text)
    return path


def _fails(path: Path, mapping: Path, fmt: str = "csv") -> str:
    with pytest.raises(SourceError) as info:
        import_log(fmt, path, mapping, path.parent / "out")  # type: ignore[arg-type]
    assert not (path.parent / "out").exists()
    return str(info.value)


def _imports(path: Path, mapping: Path, fmt: str = "csv") -> ImportResult:
    return import_log(fmt, path, mapping, path.parent / "out")  # type: ignore[arg-type]


def test_missing_and_renamed_columns_suggest_the_close_name(lab: Path) -> None:
    frame = lab_log().rename(columns={"roll_deg": "Roll_deg", "depth_m": "depth"})
    path = _write(lab, "renamed", frame)
    assert _fails(path, lab / "map.toml") == "\n".join(
        [
            f"{path}: column 'roll_deg': not in the file (mapped by columns.roll); did you "
            "mean 'Roll_deg'?",
            f"{path}: column 'depth_m': not in the file (mapped by columns.pressure); did you "
            "mean 'depth'?",
            f"{path}: the file's columns: {', '.join(frame.columns)}",
        ]
    )


def test_time_going_back(lab: Path) -> None:
    frame = lab_log()
    frame.loc[[500, 501], "t_ms"] = frame.loc[[501, 500], "t_ms"].to_numpy()
    path = _write(lab, "back", frame)
    assert _fails(path, lab / "map.toml") == (
        f"{path}: column 't_ms', row 501 (line 503): time goes back (10 after 10.01 at row 500 "
        "(line 502)); sort the log or fix its clock"
    )


def test_a_repeated_time_with_other_values(lab: Path) -> None:
    frame = lab_log()
    frame.loc[700, "t_ms"] = frame.loc[699, "t_ms"]
    path = _write(lab, "dup", frame, "parquet")
    assert _fails(path, lab / "map.toml", "parquet") == (
        f"{path}: column 't_ms', row 700: time 11.99 repeats row 699 with different values"
    )


def test_exact_duplicate_rows_are_dropped_and_counted(lab: Path) -> None:
    frame = lab_log().iloc[np.r_[np.arange(800), 799, 799, np.arange(800, 2000)]]
    result = _imports(_write(lab, "dup", frame), lab / "map.toml")
    assert result.report.dropped_rows == {"duplicate": 2}
    assert result.report.warnings == [
        "column 't_ms': 2 exact duplicate row(s) (same time, same values) dropped (first: row "
        "800 (line 802))"
    ]
    roll = next(c for c in result.report.columns if c.column == "roll")
    assert (roll.samples_in, roll.dropped) == (2002, 3)


@pytest.mark.parametrize("missing", [np.nan, np.inf, -np.inf])
def test_a_nan_or_inf_burst_longer_than_max_gap(lab: Path, missing: float) -> None:
    frame = lab_log()
    frame.loc[200:349, "gx"] = missing
    path = _write(lab, "burst", frame)
    assert _fails(path, lab / "map.toml") == (
        f"{path}: column 'gx', rows 200–349 (lines 202–351): 150 missing values in a row "
        "(t = 2.000–3.490 s): a gap of 1.51 s, longer than max_gap = 0.25 s; raise max_gap to "
        "bridge it, or cut the log there"
    )
    result = _imports(
        path, _mapping(lab, LAB_MAPPING.replace("sample_rate", "max_gap = 2.0\nsample_rate"))
    )
    gyro = next(c for c in result.report.columns if c.column == "gyro_x")
    assert (gyro.missing_in, gyro.filled) == (150, 75)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda frame: frame.drop(index=range(300, 450)),
            "column 't_ms': time jumps from 2.990 to 4.500 s between row 299 (line 301) and "
            "row 300 (line 302): a gap of 1.51 s, longer than max_gap = 0.25 s; raise max_gap "
            "to bridge it, or cut the log there",
        ),
        (
            lambda frame: frame.assign(gy=0.0),
            "column 'gy': gyro_y is stuck at 0: all 2000 samples have this one value (a dead "
            "sensor?); if the robot has no such sensor, map a constant ([columns.gyro_y] "
            "value = ...)",
        ),
    ],
    ids=["a time gap is reported once", "a dead sensor"],
)
def test_one_line_refusals(
    lab: Path, edit: Callable[[pd.DataFrame], pd.DataFrame], message: str
) -> None:
    path = _write(lab, "bad", edit(lab_log()))
    assert _fails(path, lab / "map.toml") == f"{path}: {message}"


def test_an_unknown_format_lists_the_known_ones(lab: Path) -> None:
    assert _fails(lab / "lab.csv", lab / "map.toml", "xlsx") == (
        f"{lab / 'lab.csv'}: unknown input format 'xlsx'; the known ones: csv, mcap, parquet, "
        "rosbag"
    )


def test_a_robot_plugin_that_fails_to_load_says_so(
    lab: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    robots = registry("robots")
    broken = PluginLoadError("robot plugin 'ucat' (dadyn_ucat:UCat) failed to import: boom")

    def load(name: str) -> type:
        raise broken

    monkeypatch.setattr(robots, "load", load)
    with pytest.raises(PluginLoadError) as info:
        import_log("csv", lab / "lab.csv", lab / "map.toml", lab / "out", robot="ucat")
    assert info.value is broken
    assert not (lab / "out").exists()


def test_a_sensor_stuck_for_a_while_is_a_warning(lab: Path) -> None:
    frame = lab_log()
    frame.loc[100:450, "gy"] = 1.5
    result = _imports(_write(lab, "stuck", frame), lab / "map.toml")
    assert result.report.warnings == [
        "column 'gy': gyro_y is stuck at 0.0261799 for 3.5 s at rows 100–450 (lines 102–452)"
    ]


def test_mixed_sample_rates_are_reported(lab: Path) -> None:
    frame = lab_log().iloc[np.r_[np.arange(0, 1000), np.arange(1000, 2000, 2)]]
    frame.loc[1::5, "depth_m"] = np.nan
    result = _imports(_write(lab, "mixed", frame), lab / "map.toml")
    assert result.report.warnings[0] == (
        "column 't_ms': mixed sample rates: 100 Hz from row 0 (line 2), 50 Hz from row 1000 "
        "(line 1002); all are resampled to one rate"
    )
    assert len(result.recording.table) == 1000


def test_a_slow_sensor_is_reported_as_upsampled(lab: Path) -> None:
    frame = lab_log()
    frame.loc[frame.index % 10 != 0, "depth_m"] = np.nan
    result = _imports(_write(lab, "slow", frame), lab / "map.toml")
    assert result.report.warnings == [
        "column 'depth_m': pressure is sampled at 10 Hz, below the output rate 50 Hz: "
        "upsampled by linear interpolation"
    ]
    pressure = next(c for c in result.report.columns if c.column == "pressure")
    assert (pressure.missing_in, pressure.filled, pressure.exact) == (1800, 796, 200)
    assert result.report.rows_out == 996


@pytest.mark.parametrize(
    ("line", "message"),
    [
        (
            'roll = { from = "roll_deg", unit = "deg" }',
            "column 'roll_deg': roll: values span -4.584 to 4.584 (more than 7 rad): looks like "
            'degrees; set unit = "deg" in [columns.roll]',
        ),
        (
            'fin1_offset = { from = "s1_off", unit = "deg" }',
            "column 's1_off': fin1_offset: values reach -83.71 (|fin1_offset| > 2π): looks like "
            'degrees; set unit = "deg" in [columns.fin1_offset]',
        ),
        (
            'yaw = { from = "yaw_deg", unit = "deg" }',
            "column 'yaw_deg': yaw turns 57.3× faster than gyro_z integrates: yaw looks like "
            'degrees; set unit = "deg" in [columns.yaw]',
        ),
        (
            'gyro_z = { from = "gz", unit = "deg/s" }',
            "column 'gz': gyro_z integrates 57.3× faster than yaw turns: gyro_z looks like "
            'degrees per second; set unit = "deg/s" in [columns.gyro_z]',
        ),
    ],
    ids=["roll", "fin-offset", "yaw", "gyro"],
)
def test_degrees_where_radians_are_expected(lab: Path, line: str, message: str) -> None:
    column = line.split(" = ")[0]
    source = line.split('"')[1]
    mapping = _mapping(lab, LAB_MAPPING.replace(line, f'{column} = "{source}"'))
    assert _fails(lab / "lab.csv", mapping) == f"{lab / 'lab.csv'}: {message}"


def test_labels_that_are_all_nan(lab: Path) -> None:
    frame = lab_log()
    frame["vel_x"] = frame["vel_y"] = frame["rate_z"] = np.nan
    path = _write(lab, "nolabels", frame)
    labelled = LAB_MAPPING + 'vx = "vel_x"\nvy = "vel_y"\nwz = "rate_z"\n'
    result = _imports(path, _mapping(lab, labelled))
    assert result.report.warnings == [
        "column 'vel_x', column 'vel_y', column 'rate_z': the labels are all NaN; derived from "
        "the poses instead"
    ]
    assert np.isfinite(result.recording.table["vx"]).mean() > 0.95
    no_poses = "\n".join(ln for ln in labelled.splitlines() if not ln.startswith("pose_"))
    (lab / "out").rename(lab / "first")
    assert _fails(path, _mapping(lab, no_poses)) == (
        f"{path}: column 'vel_x', column 'vel_y', column 'rate_z': the labels are all NaN; map "
        "pose_x, pose_y and pose_yaw to derive them, or set [labels] required = false to "
        "import without labels"
    )
    allowed = _imports(path, _mapping(lab, no_poses + "\n[labels]\nrequired = false\n"))
    assert allowed.report.warnings == [
        "column 'vel_x', column 'vel_y', column 'rate_z': the labels are all NaN"
    ]
    assert allowed.recording.table["vx"].isna().all()


def test_no_labels_at_all(lab: Path) -> None:
    text = "\n".join(ln for ln in LAB_MAPPING.splitlines() if not ln.startswith("pose_"))
    assert _fails(lab / "lab.csv", _mapping(lab, text)) == (
        f"{lab / 'lab.csv'}: no labels: map vx, vy and wz, or pose_x, pose_y and pose_yaw "
        "(labels are derived from poses), or set [labels] required = false"
    )


def test_a_truncated_csv_loses_its_last_line_only(lab: Path) -> None:
    data = (lab / "lab.csv").read_bytes()
    path = lab / "cut.csv"
    path.write_bytes(data[:-40])
    result = _imports(path, lab / "map.toml")
    assert result.report.dropped_rows == {"truncated": 1}
    assert result.report.warnings == [
        "line 2001: the last line is incomplete (18 of 23 fields; the file looks truncated): "
        "dropped"
    ]
    assert result.report.rows_in == 2000 and len(result.recording.table) == 1000


def test_a_truncated_parquet_file(lab: Path) -> None:
    data = (lab / "lab.parquet").read_bytes()
    path = lab / "cut.parquet"
    path.write_bytes(data[: len(data) // 2])
    assert _fails(path, lab / "map.toml", "parquet") == (
        f"{path}: the file does not end with the Parquet footer ('PAR1'): it is truncated or "
        "not a Parquet file"
    )


def test_text_in_a_numeric_column(lab: Path) -> None:
    frame = lab_log().astype({"gx": object})
    frame.loc[17, "gx"] = "err"
    frame.loc[40, "gx"] = "err"
    path = _write(lab, "text", frame)
    assert _fails(path, lab / "map.toml") == (
        f"{path}: column 'gx', row 17 (line 19): 'err' is not a number (and 1 more)"
    )


def test_an_empty_file(lab: Path) -> None:
    path = lab / "empty.csv"
    path.write_bytes(b"")
    assert _fails(path, lab / "map.toml") == f"{path}: the file is empty"


def _edit_lines(lab: Path, name: str, edit: Callable[[list[str]], None]) -> Path:
    lines = (lab / "lab.csv").read_text().splitlines(keepends=True)
    edit(lines)
    path = lab / f"{name}.csv"
    path.write_text("".join(lines))
    return path


def _cut(lines: list[str], *indices: int) -> None:
    for i in indices:
        lines[i] = ",".join(lines[i].split(",")[:4]) + "\n"


def test_a_csv_line_cut_short_mid_file_is_warned_with_its_line(lab: Path) -> None:
    path = _edit_lines(lab, "short", lambda lines: _cut(lines, 500))
    result = _imports(path, lab / "map.toml")
    assert result.report.warnings == [
        "line 501: 4 of 23 fields (the line is cut short): its missing fields are NaN"
    ]
    gyro = next(c for c in result.report.columns if c.column == "gyro_x")
    assert gyro.missing_in == 1
    many = _edit_lines(lab, "shorter", lambda lines: _cut(lines, *range(100, 1100, 100)))
    assert _imports(many, lab / "map.toml").report.warnings == [
        "lines 101, 201, 301, 401, 501 and 5 more: fewer fields than the header's 23 (the "
        "lines are cut short): their missing fields are NaN"
    ]


def test_a_csv_line_with_extra_fields_is_refused(lab: Path) -> None:
    def extra(lines: list[str]) -> None:
        lines[600] = lines[600].rstrip("\n") + ",1.0,2.0\n"

    path = _edit_lines(lab, "extra", extra)
    assert _fails(path, lab / "map.toml") == (
        f"{path}: line 601: more fields than the header's 23: a field separator too many or a "
        "column without a header name, so the columns after it may be shifted; fix the "
        "line(s) or the header"
    )
