"""The sample data of ``docs/examples``: what ``make_samples.py`` makes, imported by the shipped
mappings, gives back the simulated recordings it came from, and the docs show the mappings
as they ship."""

from __future__ import annotations

import importlib.util
import re
import warnings
from pathlib import Path
from types import ModuleType

import numpy as np
import pandas as pd
import pytest

from dadyn.data.io import read_recording_folder
from dadyn.importers import import_log

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"
DOC = EXAMPLES.parent / "importing.md"
SENSORS = ["roll", "pitch", "yaw", "gyro_x", "gyro_y", "gyro_z", "acc_x", "acc_y", "acc_z"]


@pytest.fixture(scope="module")
def samples() -> ModuleType:
    spec = importlib.util.spec_from_file_location("make_samples", EXAMPLES / "make_samples.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _import(kind: str, source: Path, mapping: str, out: Path) -> pd.DataFrame:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = import_log(kind, source, EXAMPLES / "maps" / mapping, out, split="train")
    return result.recording.table


def test_the_shipped_files_are_what_the_script_makes(samples: ModuleType, tmp_path: Path) -> None:
    samples.main(["--out", str(tmp_path)])
    made = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    shipped = sorted(
        p.relative_to(EXAMPLES)
        for sub in ("logs", "bags", "labs")
        for p in (EXAMPLES / sub).rglob("*")
        if p.is_file()
    )
    assert made == shipped
    assert (tmp_path / "logs/run1.csv").read_text() == (EXAMPLES / "logs/run1.csv").read_text()
    pd.testing.assert_frame_equal(
        pd.read_parquet(tmp_path / "logs/run2.parquet"),
        pd.read_parquet(EXAMPLES / "logs/run2.parquet"),
    )
    for new, old in zip(
        read_recording_folder(tmp_path / "labs/seabee"),
        read_recording_folder(EXAMPLES / "labs/seabee"),
        strict=True,
    ):
        assert new.meta == old.meta
        pd.testing.assert_frame_equal(new.table, old.table)
    for kind, path in (("rosbag", "bags/run3"), ("mcap", "logs/run4.mcap")):
        pd.testing.assert_frame_equal(
            _import(kind, tmp_path / path, "ros.toml", tmp_path / "new"),
            _import(kind, EXAMPLES / path, "ros.toml", tmp_path / "old"),
        )


def test_the_lab_log_imports_to_the_simulated_recording(
    samples: ModuleType, tmp_path: Path
) -> None:
    """Degrees, deg/s with a flipped z, the specific force in g and a depth come back as the
    simulator's SI values, to the logger's rounding."""
    truth = samples.simulate("log-0", None, samples.LOG_SECONDS, samples.LOG_SEED).table
    table = _import("csv", EXAMPLES / "logs/run1.csv", "lab.toml", tmp_path)
    assert len(table) == len(truth)
    np.testing.assert_allclose(table["time"], truth["time"], atol=1e-9)
    np.testing.assert_allclose(table[SENSORS[:6]], truth[SENSORS[:6]], atol=2e-5)
    np.testing.assert_allclose(table[SENSORS[6:]], truth[SENSORS[6:]], atol=5e-4)
    np.testing.assert_allclose(table["pressure"], truth["pressure"], atol=1.0)
    np.testing.assert_allclose(table["fin_freq"], truth["fin_freq"], atol=1e-3)
    np.testing.assert_allclose(table["fin1_amp"], truth["fin1_amp"], atol=1e-4)
    camera = truth["pose_x"].notna()
    assert (table["pose_x"].notna() == camera).all()
    np.testing.assert_allclose(table.loc[camera, "pose_x"], truth.loc[camera, "pose_x"], atol=1e-4)


@pytest.mark.parametrize(
    ("kind", "path", "index"), [("rosbag", "bags/run3", 2), ("mcap", "logs/run4.mcap", 3)]
)
def test_the_bag_imports_to_the_simulated_recording(
    samples: ModuleType, tmp_path: Path, kind: str, path: str, index: int
) -> None:
    """The IMU (specific force, quaternion), pressure, camera, fin and DVL messages come back
    as the simulator's values, the DVL as the second truth ``true_*``. The fin commands carry
    no header: timed by their receive time, 1 ms after the stamps, they start the grid 1 ms
    after the simulator's first sample, so the rows are the simulator's values 1 ms later
    (the accelerations to the error of rotating interpolated forces by interpolated angles)."""
    seconds, seed = samples.LOG_SECONDS, samples.LOG_SEED + index
    truth = samples.simulate(f"log-{index}", None, seconds, seed).table
    table = _import(kind, EXAMPLES / path, "ros.toml", tmp_path)
    at, source = table["time"].to_numpy() + 1e-3, truth["time"].to_numpy()
    assert np.diff(table["time"]).min() == pytest.approx(0.02)
    for column in [*SENSORS, "pressure"]:
        expected = np.interp(at, source, truth[column].to_numpy())
        atol = 5e-4 if column.startswith("acc_") else 1e-9
        np.testing.assert_allclose(table[column], expected, atol=atol, err_msg=column)
    for column in ("true_vx", "true_vy", "true_wz"):
        expected = np.interp(at, source[::10], truth[column].to_numpy()[::10])
        np.testing.assert_allclose(table[column], expected, atol=1e-9, err_msg=column)
    held = (np.arange(len(table)) // 5) * 5
    for column in ("fin1_amp", "fin2_offset", "fin_freq"):
        expected = truth[column].to_numpy()[held]
        np.testing.assert_allclose(table[column], expected, atol=1e-12, err_msg=column)


def test_the_docs_show_the_shipped_mappings() -> None:
    blocks = re.findall(r"```toml\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)
    assert blocks[0] == (EXAMPLES / "maps" / "lab.toml").read_text(encoding="utf-8")
    assert blocks[1] == (EXAMPLES / "maps" / "ros.toml").read_text(encoding="utf-8")
