"""Labels from simulated camera poses against the true velocity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dadyn.robot import RobotDescriptor
from dadyn.sim.calibrate import PAPER_TARGET_RMSE, clean_labels
from dadyn.sim.params import DEFAULT_SETTINGS, HydroParams
from dadyn.sim.scenarios import make_program
from dadyn.sim.simulate import sensor_table, simulate_motion


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_label_noise_is_below_30_percent_of_the_paper_rmse(
    robot: tuple[RobotDescriptor, HydroParams], seed: int
) -> None:
    """Labels of a 5 min mixed program against the labels exact poses would give (same frames,
    same pipeline): camera noise, dropouts and outliers stay under 30 % of the paper's
    target-only RMSE (vx 0.033 m/s, vy 0.027 m/s, wz 0.10 rad/s)."""
    descriptor, hydro = robot
    program = make_program("mixed", descriptor, duration=300.0, seed=seed)
    commands = program.commands(descriptor.sample_rate, descriptor.n_fins)
    sim = simulate_motion(descriptor, hydro, commands)
    table = sensor_table(descriptor, hydro, sim, seed)
    clean = clean_labels(descriptor, sim, DEFAULT_SETTINGS)
    assert table["vx"].notna().mean() > 0.6
    for c in ("vx", "vy", "wz"):
        ok = (table[c].notna() & clean[c].notna()).to_numpy()
        assert _rms(table[c].to_numpy()[ok] - clean[c].to_numpy()[ok]) < 0.3 * PAPER_TARGET_RMSE[c]


def test_labels_follow_the_true_velocity(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    """Against the instantaneous true velocity the labels also miss the fin-frequency motion
    they cannot resolve; the surge label still tracks the truth to under 40 % of the paper's
    RMSE and correlates with it almost perfectly."""
    descriptor, hydro = robot
    program = make_program("mixed", descriptor, duration=300.0, seed=3)
    commands = program.commands(descriptor.sample_rate, descriptor.n_fins)
    sim = simulate_motion(descriptor, hydro, commands, yaw=math.pi / 3)
    table = sensor_table(descriptor, hydro, sim, 3)
    ok = table["vx"].notna().to_numpy()
    label, truth = table["vx"].to_numpy()[ok], table["true_vx"].to_numpy()[ok]
    assert _rms(label - truth) < 0.4 * PAPER_TARGET_RMSE["vx"]
    assert np.corrcoef(label, truth)[0, 1] > 0.97
    assert not np.allclose(label, truth)
