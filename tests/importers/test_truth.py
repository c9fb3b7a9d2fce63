"""A lab's second truth (a DVL, motion capture) into ``true_*`` and ``clean_*``; fused labels."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dadyn.data.fused_labels import labels_from_table
from dadyn.data.io import read_recording
from dadyn.folder_robot import descriptor_to_toml
from dadyn.importers import MappingError, SourceError, import_log
from dadyn_ucat import UCAT_DESCRIPTOR
from tests.importers.factory import LAB_MAPPING, G, lab_log, specific_force

LABBOT = UCAT_DESCRIPTOR.model_copy(update={"name": "labbot", "sample_rate": 50.0})
DVL_RATE_STEP = 20
"""The DVL reports every 20th row of the 100 Hz log (5 Hz); NaN between."""


def _body_velocity(t: np.ndarray) -> np.ndarray:
    """(N, 3) the true vx, vy, wz of the lab log's camera track (x = 0.1 t, y = 0.05 t, yaw
    0.02 t)."""
    yaw = 0.02 * t
    vx = np.cos(yaw) * 0.1 + np.sin(yaw) * 0.05
    vy = -np.sin(yaw) * 0.1 + np.cos(yaw) * 0.05
    return np.column_stack([vx, vy, np.full(t.size, 0.02)])


def _with_truth(folder: Path, mapping_extra: str) -> tuple[Path, Path]:
    frame = lab_log()
    t = (frame["t_ms"].to_numpy() - frame["t_ms"].iloc[0]) / 1000.0
    truth = _body_velocity(t)
    seen = np.arange(len(frame)) % DVL_RATE_STEP == 0
    frame["dvl_u_cms"] = np.where(seen, 100.0 * truth[:, 0], np.nan)
    frame["dvl_v_cms"] = np.where(seen, 100.0 * truth[:, 1], np.nan)
    frame["mocap_r_dps"] = np.degrees(truth[:, 2])
    frame["mocap_u"] = truth[:, 0]
    frame.to_csv(folder / "lab.csv", index=False)
    (folder / "map.toml").write_text(LAB_MAPPING + mapping_extra)
    return folder / "lab.csv", folder / "map.toml"


TRUTH_MAPPING = """true_vx = { from = "dvl_u_cms", unit = "cm/s" }
true_vy = { from = "dvl_v_cms", unit = "cm/s" }
true_wz = { from = "mocap_r_dps", unit = "deg/s" }
clean_vx = "mocap_u"
"""


def test_a_second_truth_is_imported_into_the_diagnostic_columns(tmp_path: Path) -> None:
    """A 5 Hz DVL in cm/s and a motion-capture yaw rate in deg/s become SI ``true_*`` on the
    sample grid (interpolated between DVL pings, as labels are); the labels are still derived
    from the camera."""
    log, mapping = _with_truth(tmp_path, TRUTH_MAPPING)
    result = import_log("csv", log, mapping, tmp_path / "out")
    table = read_recording(result.path).table
    t = table["time"].to_numpy()
    truth = _body_velocity(t)
    inner = slice(20, -20)
    for j, c in enumerate(("true_vx", "true_vy", "true_wz")):
        np.testing.assert_allclose(table[c].to_numpy()[inner], truth[inner, j], atol=2e-5)
    np.testing.assert_allclose(table["clean_vx"].to_numpy()[inner], truth[inner, 0], atol=1e-9)
    assert "clean_vy" not in table.columns
    columns = list(table.columns)
    assert columns.index("true_vx") > columns.index("pose_yaw")
    assert columns.index("clean_vx") > columns.index("true_wz")
    kinds = {c.column: (c.kind, c.source) for c in result.report.columns}
    assert kinds["true_vx"] == ("labels", "dvl_u_cms [cm/s]")
    assert kinds["vx"][0] == "derived"


def test_a_truth_in_cm_per_s_without_its_unit_is_refused_like_a_label(tmp_path: Path) -> None:
    """Into a robot folder (so speeds are bounded by the robot's size): a DVL in cm/s mapped
    as m/s is one line naming the source column, the bound and the fix."""
    log, mapping = _with_truth(tmp_path, TRUTH_MAPPING.replace(', unit = "cm/s"', "", 1))
    out = tmp_path / "labbot"
    out.mkdir()
    (out / "robot.toml").write_text(descriptor_to_toml(LABBOT))
    with pytest.raises(SourceError) as err:
        import_log("csv", log, mapping, out)
    (line,) = str(err.value).splitlines()
    assert line.startswith(f"{log}: column 'dvl_u_cms', row 0 (line 2): true_vx reaches ")
    assert "body lengths/s of robot 'labbot'" in line
    assert "give speeds in m/s (cm/s × 0.01)" in line


@pytest.mark.parametrize("column", ["true_vx", "clean_vx"])
def test_a_truth_with_an_angle_unit_is_a_mapping_error(tmp_path: Path, column: str) -> None:
    log, mapping = _with_truth(tmp_path, f'{column} = {{ from = "mocap_u", unit = "deg" }}\n')
    with pytest.raises(MappingError) as err:
        import_log("csv", log, mapping, tmp_path / "out")
    assert str(err.value) == (
        f"{mapping}: columns.{column}.unit: 'deg' is not a velocity unit; use one of: m/s, "
        f"cm/s, mm/s (for {column})"
    )


def test_fused_labels_on_import(tmp_path: Path) -> None:
    """``labels="fused"`` (``dadyn import --labels fused``) derives the labels with the IMU:
    from a body-frame, gravity-included accelerometer they are the fused pipeline on the
    recording's own canonical columns (so the accelerations were made canonical first), on
    the rows the pose labels have, and the sidecar says so."""
    frame = lab_log()
    t = np.arange(len(frame)) / 100.0
    frame["ax"], frame["ay"], frame["az"] = (specific_force(t) / G).T
    frame.to_csv(tmp_path / "lab.csv", index=False)
    body = '\n[acceleration]\ngravity = "included"\nframe = "body"\n'
    (tmp_path / "map.toml").write_text(LAB_MAPPING + body)
    args = ("csv", tmp_path / "lab.csv", tmp_path / "map.toml")
    poses = import_log(*args, tmp_path / "poses")  # type: ignore[arg-type]
    fused = import_log(*args, tmp_path / "fused", labels="fused")  # type: ignore[arg-type]
    a, b = poses.recording.table, fused.recording.table
    expected = labels_from_table(b, "fused", smoothing_window=0.5)
    pd.testing.assert_frame_equal(b[["vx", "vy", "wz"]], expected, check_exact=True)
    assert b["vx"].isna().equals(a["vx"].isna())
    assert not np.allclose(a["wz"].dropna(), b["wz"].dropna(), atol=1e-3)
    assert "labels" not in poses.recording.meta.provenance
    assert fused.recording.meta.provenance["labels"] == "fused"
    source = {c.column: c.source for c in fused.report.columns}["wz"]
    assert source == "pose_x, pose_y, pose_yaw, gyro_y, gyro_z, roll, pitch, acc_x, acc_y"


def test_fused_labels_from_the_mapping_and_mapped_labels_kept(tmp_path: Path) -> None:
    """``[labels] mode = "fused"`` in the mapping is the same as the flag; a mapping that maps
    vx, vy, wz keeps them, with a warning that the mode had nothing to derive."""
    frame = lab_log()
    frame["u"], frame["v"], frame["r"] = 0.1, 0.05, 0.02
    log = tmp_path / "lab.csv"
    frame.to_csv(log, index=False)
    (tmp_path / "flag.toml").write_text(LAB_MAPPING)
    (tmp_path / "mode.toml").write_text(LAB_MAPPING + '\n[labels]\nmode = "fused"\n')
    flag = import_log("csv", log, tmp_path / "flag.toml", tmp_path / "a", labels="fused")
    mode = import_log("csv", log, tmp_path / "mode.toml", tmp_path / "b")
    pd.testing.assert_frame_equal(flag.recording.table, mode.recording.table, check_exact=True)

    labels = 'vx = "u"\nvy = "v"\nwz = "r"\n'
    (tmp_path / "mapped.toml").write_text(LAB_MAPPING + labels)
    kept = import_log("csv", log, tmp_path / "mapped.toml", tmp_path / "c", labels="fused")
    assert {c.column: c.kind for c in kept.report.columns}["vx"] == "labels"
    np.testing.assert_allclose(kept.recording.table["wz"], 0.02, atol=1e-9)
    (warning,) = [w for w in kept.report.warnings if "mode = fused" in w]
    assert warning.endswith("derives labels only when vx, vy and wz are not mapped")
