"""The mappings and the robot.toml fragment in docs/importing.md are valid as written."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from dadyn.folder_robot import _features
from dadyn.importers.mapping import parse_mapping

DOC = Path(__file__).resolve().parents[2] / "docs" / "importing.md"
BLOCKS = re.findall(r"```toml\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)


def test_the_csv_mapping_is_valid() -> None:
    mapping = parse_mapping(BLOCKS[0], source="importing.md", kind="tabular")
    assert mapping.columns["pressure"].water_density == 1025.0
    assert mapping.acceleration.frame == "body"


def test_the_bag_mappings_are_valid() -> None:
    mapping = parse_mapping(BLOCKS[1], source="importing.md", kind="rosbag")
    assert mapping.rosbag is not None and mapping.rosbag.fins is not None
    assert mapping.outputs("rosbag")["true_wz"] == "columns.true_wz"
    custom = BLOCKS[1].split("[rosbag.fins]")[0] + BLOCKS[2]
    parsed = parse_mapping(custom, source="importing.md", kind="rosbag")
    assert parsed.rosbag is not None
    assert list(parsed.rosbag.types) == ["lab_msgs/msg/FinCommand"]


def test_the_features_table_parses() -> None:
    block = next(b for b in BLOCKS if b.startswith("[features]"))
    features, issues = _features(tomllib.loads(block)["features"], "robot.toml")
    assert issues == [] and features["fin3_amp"] == "fin1_amp" and features["fin4_amp"] == 0.0


def test_the_range_table_states_the_bounds_in_use() -> None:
    from dadyn.data import ranges

    text = DOC.read_text(encoding="utf-8")
    assert f"robust z-score of {ranges.SPIKE_Z:g}" in text
    assert f"±{ranges.MAX_BODY_LENGTHS_PER_S:g} · `L` per second" in text
    assert f"{ranges.PRESSURE_MIN / 1e5:g}e5 Pa to" in text
    assert f"{ranges.MAX_DEPTH:g} m of sea water" in text
    assert f"{ranges.FIN_TOLERANCE * 100:g} % of its width + {ranges.FIN_TOLERANCE_ABS:g}" in text
    assert f"more than {ranges.ERROR_FRACTION * 100:g} % of the rows" in text
    assert f"exceeds {ranges.HARD_FACTOR:g}× the bound" in text
    assert f"0 to {ranges.MAX_FIN_FREQUENCY:g} Hz for frequencies" in text
    assert (
        f"(at least {ranges.MIN_RATE_FREQUENCY:g} Hz, at most {ranges.MAX_FIN_FREQUENCY:g}" in text
    )
    assert f"between 1/{ranges.UNIT_RATIO:g} and {ranges.UNIT_RATIO:g}" in text
    assert (
        f"less than {ranges.MIN_TURN:g} rad" in text and f"fewer than {ranges.MIN_WINDOWS}" in text
    )
    assert f"{ranges.MIN_SAMPLE_RATE:g} to {ranges.MAX_SAMPLE_RATE:,g} Hz".replace(",", " ") in text
    assert f"no step over {ranges.GAP_STEPS:g} median steps" in text


def test_the_truth_and_label_mode_fragments_are_valid() -> None:
    truth = next(b for b in BLOCKS if b.startswith("[columns]\ntrue_vx")).strip()
    fused = next(b for b in BLOCKS if 'mode = "fused"' in b)
    with_truth = BLOCKS[0].replace("[columns]", truth, 1)
    mapping = parse_mapping(with_truth, source="md", kind="tabular")
    assert mapping.columns["true_vx"].unit == "cm/s"
    assert mapping.columns["true_wz"].unit == "deg/s"
    labels = parse_mapping(BLOCKS[0] + fused, source="md", kind="tabular").labels
    assert (labels.mode, labels.bias_window, labels.accelerometer) == ("fused", 30.0, True)
