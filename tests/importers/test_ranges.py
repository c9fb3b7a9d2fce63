"""Physical range checks in the importer: spikes dropped before resampling, bar, degrees."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dadyn.data.ranges import column_bounds
from dadyn.folder_robot import descriptor_to_toml
from dadyn.importers import SourceError, import_log
from dadyn_ucat import UCAT_DESCRIPTOR
from tests.importers.factory import LAB_MAPPING, lab_log

LABBOT = UCAT_DESCRIPTOR.model_copy(update={"name": "labbot", "sample_rate": 50.0})


def _robot_folder(path: Path) -> Path:
    path.mkdir()
    (path / "robot.toml").write_text(descriptor_to_toml(LABBOT))
    return path


@pytest.mark.parametrize("robot_folder", [True, False], ids=["labbot", "no-descriptor"])
def test_a_huge_spike_is_dropped_before_resampling(tmp_path: Path, robot_folder: bool) -> None:
    clean, spiky = lab_log(3000), lab_log(3000)
    spiky.loc[777, "ax"] = 1e300
    (tmp_path / "map.toml").write_text(LAB_MAPPING)
    for name, frame in (("clean", clean), ("spiky", spiky)):
        frame.to_csv(tmp_path / f"{name}.csv", index=False)
    out = _robot_folder(tmp_path / "out") if robot_folder else tmp_path / "out"
    ref = import_log("csv", tmp_path / "clean.csv", tmp_path / "map.toml", out)
    res = import_log("csv", tmp_path / "spiky.csv", tmp_path / "map.toml", out)
    acc = res.recording.table["acc_x"].to_numpy()
    bound = column_bounds(LABBOT)["acc_x"].hi
    assert np.isfinite(acc).all() and np.abs(acc).max() < bound
    assert len(acc) == len(ref.recording.table)
    assert np.abs(acc - ref.recording.table["acc_x"].to_numpy()).max() < 1e-3
    spikes = [w for w in res.report.warnings if "single-sample spikes" in w]
    assert len(spikes) == 1
    assert spikes[0].startswith(
        "column 'ax', row 777 (line 779): acc_x: 1 of 3000 rows (rows 777) dropped as "
        "single-sample spikes"
    )
    assert "worst 9.80665e+300" in spikes[0]
    assert not any("single-sample" in w for w in ref.report.warnings)


def test_pressure_in_bar_mapped_as_pa_is_refused(tmp_path: Path) -> None:
    frame = lab_log()
    frame["p_bar"] = (101_325.0 + 1000.0 * 9.80665 * frame["depth_m"]) / 1e5
    frame.to_csv(tmp_path / "bar.csv", index=False)
    text = LAB_MAPPING.replace(
        'pressure = { from = "depth_m", convert = "depth_to_pressure" }',
        'pressure = { from = "p_bar", unit = "Pa" }',
    )
    (tmp_path / "map.toml").write_text(text)
    with pytest.raises(SourceError) as err:
        import_log("csv", tmp_path / "bar.csv", tmp_path / "map.toml", tmp_path / "out")
    (line,) = str(err.value).splitlines()
    assert line.startswith(f"{tmp_path / 'bar.csv'}: column 'p_bar', row 0 (line 2): pressure ")
    assert "in 2000 of 2000 rows" in line and "bar × 1e5" in line


def test_a_vertical_fin_offset_in_degrees_is_refused_by_the_robots_range(tmp_path: Path) -> None:
    lab_log().to_csv(tmp_path / "lab.csv", index=False)
    text = LAB_MAPPING.replace(
        'fin3_offset = { from = "s3_off", unit = "deg" }', 'fin3_offset = "s3_off"'
    )
    assert text != LAB_MAPPING
    (tmp_path / "map.toml").write_text(text)
    out = _robot_folder(tmp_path / "labbot")
    with pytest.raises(SourceError) as err:
        import_log("csv", tmp_path / "lab.csv", tmp_path / "map.toml", out)
    (line,) = str(err.value).splitlines()
    assert line.startswith(f"{tmp_path / 'lab.csv'}: column 's3_off', row ")
    assert "beyond offset_range [-0.05, 0.05] rad of fin" in line and "robot 'labbot'" in line
    assert line.endswith('(set unit = "deg" in [columns.fin3_offset])')
