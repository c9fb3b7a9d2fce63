"""ROS 1 and ROS 2 bags written with rosbags' own writers → canonical recordings."""

from __future__ import annotations

import re
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from dadyn.importers import SourceError, import_log
from tests.importers.factory import (
    BAG_MAPPING,
    FIN_TYPE,
    TRUTH,
    BagSpec,
    custom_bag_mapping,
    pressure,
    write_bag,
)


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``r1.bag`` (ROS 1), ``r2`` (ROS 2), ``custom`` (ROS 2, custom fin message), mappings."""
    root = tmp_path_factory.mktemp("bags")
    write_bag(root / "r1.bag", 1)
    write_bag(root / "r2", 2)
    write_bag(root / "custom", 2, BagSpec(custom_fins=True))
    (root / "map.toml").write_text(BAG_MAPPING)
    (root / "custom.toml").write_text(custom_bag_mapping())
    return root


def _refusal(bag: Path, mapping: str, out: Path) -> str:
    """The message of the SourceError importing ``bag`` with the mapping text ``mapping``."""
    (out / "m.toml").write_text(mapping)
    with pytest.raises(SourceError) as info:
        import_log("rosbag", bag, out / "m.toml", out / "refused")
    return str(info.value)


def _truth_time(result) -> np.ndarray:
    """The truth's time (header stamps from the bag's t0) of each row."""
    first = result.recording.meta.provenance["time_origin_ns"] - 1_700_000_000 * 10**9
    return result.recording.table["time"].to_numpy() + first * 1e-9


def _check_against_truth(result) -> None:
    table = result.recording.table
    t = _truth_time(result)
    inner = slice(10, -10)
    np.testing.assert_allclose(table["roll"], TRUTH.roll(t), atol=1e-6)
    np.testing.assert_allclose(table["pitch"], TRUTH.pitch(t), atol=1e-6)
    np.testing.assert_allclose(table["yaw"], TRUTH.yaw(t), atol=1e-5)
    np.testing.assert_allclose(
        table[["gyro_x", "gyro_y", "gyro_z"]].to_numpy()[inner], TRUTH.gyro(t)[inner], atol=1e-4
    )
    np.testing.assert_allclose(
        table[["acc_x", "acc_y", "acc_z"]].to_numpy()[inner], TRUTH.acc(t)[inner], atol=1e-4
    )
    np.testing.assert_allclose(table["pressure"], pressure(t), atol=0.05)
    fins = TRUTH.fins(t - 0.001 + 1e-6)
    columns = [f"fin{i}_{f}" for i in range(1, 5) for f in ("amp", "offset")] + ["fin_freq"]
    np.testing.assert_allclose(table[columns].to_numpy(), fins, atol=1e-12)
    labelled = np.isfinite(table["wz"].to_numpy())
    assert labelled.mean() > 0.95
    np.testing.assert_allclose(table["wz"][labelled], 0.02, atol=2e-3)


@pytest.mark.parametrize("bag", ["r1.bag", "r2"])
def test_ros1_and_ros2_bags(bags: Path, bag: str, tmp_path: Path) -> None:
    result = import_log("rosbag", bags / bag, bags / "map.toml", tmp_path)
    _check_against_truth(result)
    report = result.report
    assert report.source_format == ("rosbag1" if bag.endswith(".bag") else "rosbag2")
    assert report.rows_in == 2000 + 500 + 400 + 200
    assert report.warnings == [
        "topic '/fins/cmd' (std_msgs/msg/Float64MultiArray) has no header: its messages are "
        "timed by the bag's receive time",
        "topic '/pressure' field fluid_pressure: pressure is sampled at 20 Hz, below the output "
        "rate 50 Hz: upsampled by linear interpolation",
    ]
    by = {c.column: c for c in report.columns}
    assert by["acc_x"].source == "/imu/data linear_acceleration.x"
    assert (by["pose_x"].kind, by["pose_x"].samples_in, by["pose_x"].exact) == ("frames", 500, 499)
    assert (by["fin1_amp"].kind, by["fin1_amp"].rate_in) == ("hold", pytest.approx(10.0))
    for c in report.columns:
        assert c.exact + c.interpolated + c.filled + c.nan_out == report.rows_out
    prov = result.recording.meta.provenance
    assert prov["source_format"] == report.source_format and len(prov["source_sha256"]) == 64
    assert prov["time_origin_ns"] == 1_700_000_000 * 10**9 + 10**6
    assert prov["time_origin"] == pytest.approx(1_700_000_000.001)


def test_a_custom_fin_message(bags: Path, tmp_path: Path) -> None:
    result = import_log("rosbag", bags / "custom", bags / "custom.toml", tmp_path)
    _check_against_truth(result)
    c = next(c for c in result.report.columns if c.column == "fin2_offset")
    assert c.source == "/fins/cmd offset[1]"


def test_a_custom_type_missing_from_the_bag_comes_from_the_mapping(
    bags: Path, tmp_path: Path
) -> None:
    bag = tmp_path / "nodef"
    write_bag(bag, 2, BagSpec(custom_fins=True, seconds=5.0))
    with sqlite3.connect(next(bag.glob("*.db3"))) as db:
        db.execute("DELETE FROM message_definitions WHERE topic_type = ?", (FIN_TYPE,))
    result = import_log("rosbag", bag, bags / "custom.toml", tmp_path / "out")
    assert result.recording.table["fin1_amp"].notna().all()
    without = custom_bag_mapping().split("[rosbag.types]")[0]
    assert _refusal(bag, without, tmp_path) == (
        f"{bag}: topic '/fins/cmd': the bag does not define its type {FIN_TYPE}; give its .msg "
        f'definition in [rosbag.types] ("{FIN_TYPE}" = """...""")'
    )


def test_a_bag_without_the_mapped_topic_lists_its_topics(bags: Path, tmp_path: Path) -> None:
    text = BAG_MAPPING.replace('topic = "/imu/data"', 'topic = "/imu"')
    assert _refusal(bags / "r2", text, tmp_path) == (
        f"{bags / 'r2'}: topic '/imu': not in the bag (mapped by rosbag.imu); did you mean "
        "'/imu/data'? The bag's topics: /camera/pose (geometry_msgs/msg/PoseStamped, 500 "
        "messages), /fins/cmd (std_msgs/msg/Float64MultiArray, 200 messages), /imu/data "
        "(sensor_msgs/msg/Imu, 2000 messages), /pressure (sensor_msgs/msg/FluidPressure, 400 "
        "messages)"
    )


def test_a_topic_of_another_type(bags: Path, tmp_path: Path) -> None:
    text = BAG_MAPPING.replace(
        '[rosbag.pressure]\ntopic = "/pressure"', '[rosbag.pressure]\ntopic = "/camera/pose"'
    )
    assert _refusal(bags / "r1.bag", text, tmp_path) == (
        f"{bags / 'r1.bag'}: topic '/camera/pose': is geometry_msgs/msg/PoseStamped, "
        "rosbag.pressure expects sensor_msgs/msg/FluidPressure"
    )


def test_a_missing_field_lists_the_message_fields(bags: Path, tmp_path: Path) -> None:
    text = custom_bag_mapping().replace('fin_freq = "frequency"', 'fin_freq = "freq"')
    assert _refusal(bags / "custom", text, tmp_path) == (
        f"{bags / 'custom'}: topic '/fins/cmd', message 0: ({FIN_TYPE}) has no field 'freq'; "
        "its fields: amplitude, offset, frequency"
    )


def test_an_frd_imu(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "frd", 2, BagSpec(frd=True, seconds=8.0))
    (tmp_path / "m.toml").write_text(BAG_MAPPING.replace('frame = "flu"', 'frame = "frd"'))
    result = import_log("rosbag", bag, tmp_path / "m.toml", tmp_path / "out")
    table, t = result.recording.table, _truth_time(result)
    np.testing.assert_allclose(table["pitch"], TRUTH.pitch(t), atol=1e-6)
    np.testing.assert_allclose(table["yaw"], TRUTH.yaw(t), atol=1e-5)
    np.testing.assert_allclose(
        table[["acc_x", "acc_y", "acc_z"]].to_numpy()[10:-10], TRUTH.acc(t)[10:-10], atol=1e-4
    )


def test_an_imu_without_orientation(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "noq", 2, BagSpec(orientation=False, seconds=3.0))
    assert _refusal(bag, BAG_MAPPING, tmp_path) == (
        f"{bag}: topic '/imu/data': orientation is all zeros (the IMU gives no attitude); set "
        "orientation = false in [rosbag.imu] and map roll, pitch and yaw from another topic"
    )


def test_bag_receive_times(bags: Path, tmp_path: Path) -> None:
    (tmp_path / "m.toml").write_text(
        BAG_MAPPING.replace('split = "train"\n', 'split = "train"\n\n[rosbag]\nstamp = "bag"\n')
    )
    result = import_log("rosbag", bags / "r2", tmp_path / "m.toml", tmp_path / "out")
    assert result.recording.meta.provenance["time_origin_ns"] == 1_700_000_000 * 10**9 + 10**6
    assert not any("no header" in w for w in result.report.warnings)
    roll = result.recording.table["roll"].to_numpy()
    np.testing.assert_allclose(roll[5:50], TRUTH.roll(np.arange(5, 50) / 50.0), atol=1e-7)
    assert abs(roll[10] - TRUTH.roll(0.201)) > 1e-5


def test_not_a_bag(tmp_path: Path) -> None:
    (tmp_path / "x.txt").write_text("")
    assert _refusal(tmp_path / "x.txt", BAG_MAPPING, tmp_path) == (
        f"{tmp_path / 'x.txt'}: not a ROS bag: give a .bag file (ROS 1), a bag folder with "
        "metadata.yaml (ROS 2) or an .mcap file"
    )


def test_a_ros1_bag_damaged_mid_file_is_located(bags: Path, tmp_path: Path) -> None:
    data = bytearray((bags / "r1.bag").read_bytes())
    third = len(data) // 3
    data[third : third + 2000] = b"\xab" * 2000
    (tmp_path / "bad.bag").write_bytes(bytes(data))
    message = _refusal(tmp_path / "bad.bag", BAG_MAPPING, tmp_path)
    assert "\n" not in message
    assert re.fullmatch(
        re.escape(f"{tmp_path / 'bad.bag'}: topic '/imu/data', message ")
        + r"\d+: the file is damaged and cannot be read from here on \(Got only \d+ of "
        r"requested \d+ bytes\); copy it from the robot again, or cut the damaged part off "
        r"with a bag tool \(rosbag filter\)",
        message,
    ), message
