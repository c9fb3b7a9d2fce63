"""The per-feature two-sample statistic, and the gap between the two robots."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dadyn.data.recording import Recording, RecordingMeta
from dadyn.sim.gap import feature_columns, feature_gap
from dadyn.sim.scenarios import make_program
from dadyn.sim.simulate import simulate_recording

from .helpers import ROBOTS


def _rec(table: pd.DataFrame) -> Recording:
    return Recording(RecordingMeta(robot="x", recording_id="r", sample_rate=50.0), table)


def test_ks_is_zero_for_the_same_sample_and_large_for_a_shift() -> None:
    rng = np.random.default_rng(0)
    x = pd.DataFrame({"gyro_z": rng.normal(size=5000), "pressure": rng.normal(size=5000)})
    same = feature_gap([_rec(x)], [_rec(x)], ["gyro_z", "pressure"])
    assert same["ks"].tolist() == [0.0, 0.0]
    shifted = feature_gap(
        [_rec(x)], [_rec(x.assign(gyro_z=x["gyro_z"] + 2.0))], ["gyro_z", "pressure"]
    )
    assert shifted.set_index("feature")["ks"]["gyro_z"] > 0.6
    assert shifted.set_index("feature")["ks"]["pressure"] == 0.0


@pytest.mark.slow
def test_the_two_robots_differ_more_than_two_runs_of_one() -> None:
    recs = {}
    for k, (name, (descriptor, hydro)) in enumerate(sorted(ROBOTS.items())):
        recs[name] = [
            simulate_recording(
                descriptor,
                hydro,
                make_program("mixed", descriptor, duration=240.0, seed=s),
                seed=s,
                recording_id=f"r{s}",
                split=None,
            )
            for s in (2 * k, 2 * k + 1)
        ]
    columns = feature_columns(recs["ucat"])
    assert "time" not in columns and "fin4_offset" in columns and "vx" not in columns
    between = feature_gap(recs["ucat"][:1], recs["microcat"][:1]).set_index("feature")["ks"]
    within = feature_gap(recs["ucat"][:1], recs["ucat"][1:]).set_index("feature")["ks"]
    physical = ["pressure", "gyro_x", "gyro_y", "gyro_z", "acc_x", "acc_z", "fin1_amp", "fin_freq"]
    assert (between[physical] > within[physical]).mean() >= 0.75
    assert between[["gyro_y", "fin1_amp", "fin_freq"]].min() > 0.2


def test_a_simulated_robot_plugin_gives_its_cached_recordings(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The plugin path: ``MicroCat.recordings()`` → ``default_dataset`` in its ``cache_dir``."""
    from dadyn_microcat import MicroCat

    robot = MicroCat(
        MicroCat.Config(minutes=0.1, val_minutes=0.1, test_minutes=0.1, seed=4, cache_dir=tmp_path)
    )
    recs = robot.recordings()
    assert sorted(r.meta.split for r in recs) == ["test", "test", "test", "train", "val"]
    assert all(r.meta.provenance["simulator"] == "dadyn.sim" for r in recs)
    assert len(list(tmp_path.glob("microcat-*"))) == 1
