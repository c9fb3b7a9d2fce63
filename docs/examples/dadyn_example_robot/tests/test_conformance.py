"""SeaBee's and the moments aligner's own tests, as a plugin author writes them.

Run with ``pytest tests`` once the package is installed (``pip install .``): the plugins are
found through the entry points in ``pyproject.toml``, exactly as dadyn finds them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from dadyn_example_robot import SEABEE, SeaBee
from dadyn_example_robot.aligner import MomentAligner

from dadyn import registry
from dadyn.data.io import write_recording
from dadyn.data.recording import Recording, RecordingMeta
from dadyn.data.schema import SENSOR_COLUMNS, fin_columns
from dadyn.plugin import contract_problems
from dadyn.testing import check_aligner, check_robot


def _recording(recording_id: str, split: str, n: int = 200) -> Recording:
    """A canonical SeaBee recording: 50 Hz, four fins, labels, values in physical ranges
    (absolute pressure in Pa, small angles and rates, fin commands within SeaBee's ranges)."""
    rng = np.random.default_rng(0)
    table = pd.DataFrame({"time": np.arange(n) / SEABEE.sample_rate})
    fins = fin_columns(SEABEE.n_fins)
    for column in [*SENSOR_COLUMNS[1:], *fins, "vx", "vy", "wz"]:
        table[column] = 0.1 * rng.normal(size=n)
    table["pressure"] = 1.1e5 + 100.0 * rng.normal(size=n)
    for column in fins:
        low, high = (0.6, 2.0) if column == "fin_freq" else (0.0, 0.04)
        table[column] = rng.uniform(low, high, size=n)
    meta = RecordingMeta(
        robot="seabee", recording_id=recording_id, sample_rate=SEABEE.sample_rate, split=split
    )
    return Recording(meta=meta, table=table)


def test_the_robot_meets_the_plugin_contract() -> None:
    assert contract_problems(SeaBee) == []
    check_robot(SeaBee)
    robot = registry.robots.create("seabee")
    assert robot.descriptor() == SEABEE


def test_the_robot_reads_its_recordings(tmp_path: Path) -> None:
    for rid, split in (("train-0", "train"), ("val-0", "val"), ("test-0", "test")):
        write_recording(_recording(rid, split), tmp_path / f"{rid}.parquet")
    robot = registry.robots.create("seabee", {"data_dir": str(tmp_path)})
    recordings = robot.recordings()
    assert [r.recording_id for r in recordings] == ["test-0", "train-0", "val-0"]
    assert {r.meta.split for r in recordings} == {"train", "val", "test"}


def test_the_aligner_conforms() -> None:
    check_aligner(MomentAligner)
    check_aligner(registry.aligners.load("moments"), MomentAligner.Config(spread_weight=0.0))
