"""Bare MCAP files (no metadata.yaml), written with ``mcap_ros2``'s writer as Foxglove and
non-ROS loggers write them, import like the same messages in a ROS 2 bag folder."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from dadyn.importers import SourceError, import_log
from tests.importers.factory import BAG_MAPPING, BagSpec, write_bag, write_mcap

SPEC = BagSpec(seconds=6.0)


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``bare.mcap`` (mcap_ros2), ``bag`` (a ROS 2 bag folder with mcap storage), the mapping."""
    root = tmp_path_factory.mktemp("mcap")
    write_mcap(root / "bare.mcap", SPEC)
    write_bag(root / "bag", 2, SPEC, storage="mcap")
    (root / "map.toml").write_text(BAG_MAPPING)
    return root


def _same_recording(a, b) -> None:
    pd.testing.assert_frame_equal(a.recording.table, b.recording.table, check_exact=True)
    assert a.report.columns == b.report.columns
    assert a.report.warnings == b.report.warnings
    for key in ("time_origin", "time_origin_ns"):
        assert a.recording.meta.provenance[key] == b.recording.meta.provenance[key]


def test_a_bare_mcap_imports_as_the_bag_folder_does(logs: Path, tmp_path: Path) -> None:
    bag = import_log("rosbag", logs / "bag", logs / "map.toml", tmp_path / "bag")
    bare = import_log("mcap", logs / "bare.mcap", logs / "map.toml", tmp_path / "bare")
    _same_recording(bag, bare)
    assert (bag.report.source_format, bare.report.source_format) == ("rosbag2", "mcap")
    assert bare.recording.meta.provenance["source_format"] == "mcap"
    assert bare.report.rows_out == bag.report.rows_out == 298


def test_a_bag_folders_mcap_file_alone_imports_the_same(logs: Path, tmp_path: Path) -> None:
    alone = tmp_path / "alone.mcap"
    shutil.copy(logs / "bag" / "bag.mcap", alone)
    inside = import_log("rosbag", logs / "bag" / "bag.mcap", logs / "map.toml", tmp_path / "in")
    bare = import_log("rosbag", alone, logs / "map.toml", tmp_path / "out")
    _same_recording(inside, bare)
    assert (inside.report.source_format, bare.report.source_format) == ("rosbag2", "mcap")


def _json_mcap(path: Path, topics: list[str]) -> Path:
    from mcap.writer import Writer

    with path.open("wb") as handle:
        writer = Writer(handle)
        writer.start()
        schema = writer.register_schema("sensor_msgs/msg/Imu", "jsonschema", b"{}")
        for topic in topics:
            channel = writer.register_channel(topic, "json", schema)
            for k in range(5):
                data = json.dumps({"k": k}).encode()
                writer.add_message(channel, log_time=k, data=data, publish_time=k)
        writer.finish()
    return path


def test_messages_dadyn_cannot_decode_are_one_line(logs: Path, tmp_path: Path) -> None:
    path = _json_mcap(tmp_path / "json.mcap", ["/imu/data", "/camera/meta"])
    with pytest.raises(SourceError) as info:
        import_log("mcap", path, logs / "map.toml", tmp_path / "out")
    assert str(info.value) == (
        f"{path}: topic '/imu/data': cannot decode its messages: json-encoded with schema "
        "'sensor_msgs/msg/Imu' (jsonschema encoding); dadyn reads ROS 2 messages (cdr with a "
        "ros2msg schema)"
    )


def test_a_file_that_is_not_mcap(logs: Path, tmp_path: Path) -> None:
    path = tmp_path / "junk.mcap"
    path.write_bytes(b"not an mcap file at all")
    with pytest.raises(SourceError) as info:
        import_log("mcap", path, logs / "map.toml", tmp_path / "out")
    assert str(info.value).startswith(f"{path}: cannot read the MCAP file: ")
    assert not (tmp_path / "out").exists()


def _without_statistics(source: Path, path: Path) -> Path:
    """Copy an MCAP file's schemas, channels and messages into one without statistics (as a
    logger that writes no summary counts leaves it)."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with source.open("rb") as src, path.open("wb") as dst:
        writer = Writer(dst, use_statistics=False)
        writer.start(profile="ros2")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, message in make_reader(src).iter_messages():
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(
                    schema.name, schema.encoding, schema.data
                )
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id]
                )
            writer.add_message(
                channels[channel.id], message.log_time, message.data, message.publish_time
            )
        writer.finish()
    return path


def test_a_file_without_statistics_is_scanned(logs: Path, tmp_path: Path) -> None:
    from mcap.reader import make_reader

    path = _without_statistics(logs / "bare.mcap", tmp_path / "nostats.mcap")
    with path.open("rb") as handle:
        assert make_reader(handle).get_summary().statistics is None
    bare = import_log("mcap", logs / "bare.mcap", logs / "map.toml", tmp_path / "a")
    scanned = import_log("mcap", path, logs / "map.toml", tmp_path / "b")
    _same_recording(bare, scanned)
