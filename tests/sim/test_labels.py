"""Labels from simulated camera poses against the true velocity; clean and fused labels."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest
from scipy.signal import butter, sosfiltfilt

from dadyn.data.labels import labels_from_poses
from dadyn.data.schema import CLEAN_COLUMNS, LABEL_COLUMNS, TRUTH_COLUMNS
from dadyn.robot import RobotDescriptor
from dadyn.sim.calibrate import PAPER_TARGET_RMSE
from dadyn.sim.dataset import dataset_key
from dadyn.sim.labels import clean_labels
from dadyn.sim.params import DEFAULT_SETTINGS, HydroParams, SimSettings
from dadyn.sim.robot import simulated_robot
from dadyn.sim.scenarios import make_program
from dadyn.sim.simulate import Simulation, sensor_table, simulate_motion

from .helpers import ROBOTS

MICRO = ROBOTS["microcat"]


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


def _simulate(
    descriptor: RobotDescriptor, hydro: HydroParams, seconds: float, seed: int
) -> Simulation:
    program = make_program("mixed", descriptor, duration=seconds, seed=seed)
    commands = program.commands(descriptor.sample_rate, descriptor.n_fins)
    return simulate_motion(descriptor, hydro, commands, yaw=1.0)


def test_recordings_carry_the_clean_labels(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    """``clean_vx, clean_vy, clean_wz`` follow ``true_*``, hold the labels of the exact poses,
    and, with a frame at every camera time, have labels from the smoother's first to its last
    full window, on more rows than the noisy labels (which lose the camera's dropouts)."""
    descriptor, hydro = robot
    sim = _simulate(descriptor, hydro, 60.0, 4)
    table = sensor_table(descriptor, hydro, sim, 4)
    columns = list(table.columns)
    assert columns[-6:] == [*TRUTH_COLUMNS, *CLEAN_COLUMNS]
    clean = clean_labels(descriptor, sim)
    for c in LABEL_COLUMNS:
        np.testing.assert_array_equal(table[f"clean_{c}"].to_numpy(), clean[c].to_numpy())
    defined = np.flatnonzero(table["clean_vx"].notna().to_numpy())
    half = round(DEFAULT_SETTINGS.label_smoothing_window * descriptor.sample_rate) // 2 + 1
    assert defined[0] <= half + 2 and defined[-1] >= len(table) - 1 - half - 2
    assert defined.size > 0.9 * len(table)
    assert table["vx"].notna().sum() < 0.95 * defined.size
    for c in LABEL_COLUMNS:
        assert table[f"clean_{c}"].isna().equals(table["clean_vx"].isna())


def test_the_pose_labels_are_the_pipeline_on_the_recorded_poses(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    """The default labels are :func:`labels_from_poses` on the recording's own pose columns
    with the settings' parameters, so they do not depend on the clean or fused labels."""
    descriptor, hydro = robot
    table = sensor_table(descriptor, hydro, _simulate(descriptor, hydro, 60.0, 5), 5)
    s = DEFAULT_SETTINGS
    expected = labels_from_poses(
        table["time"],
        table["pose_x"],
        table["pose_y"],
        table["pose_yaw"],
        median_window=s.label_median_window,
        smoothing_window=s.label_smoothing_window,
        max_gap=s.label_max_gap,
        outlier_threshold=s.label_outlier_threshold,
    )
    pd.testing.assert_frame_equal(table[list(LABEL_COLUMNS)], expected, check_exact=True)


def test_clean_labels_are_the_truth_at_low_frequencies(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    """Below 0.2 Hz the clean labels are the true velocity to within 5 % of its spread; over
    all frequencies they are closer to it than the noisy labels are."""
    descriptor, hydro = robot
    table = sensor_table(descriptor, hydro, _simulate(descriptor, hydro, 120.0, 2), 2)
    rows = np.flatnonzero(table["clean_vx"].notna().to_numpy())
    span = slice(rows[0], rows[-1] + 1)
    low = butter(4, 0.2, fs=descriptor.sample_rate, output="sos")
    edge = round(10 * descriptor.sample_rate)
    for c in LABEL_COLUMNS:
        clean = table[f"clean_{c}"].to_numpy()[span]
        truth = table[f"true_{c}"].to_numpy()[span]
        slow = sosfiltfilt(low, clean) - sosfiltfilt(low, truth)
        assert _rms(slow[edge:-edge]) < 0.05 * np.std(truth)
        ok = (table[c].notna() & table[f"clean_{c}"].notna()).to_numpy()
        label_error = _rms((table[c] - table[f"true_{c}"]).to_numpy()[ok])
        clean_error = _rms((table[f"clean_{c}"] - table[f"true_{c}"]).to_numpy()[ok])
        assert clean_error < label_error


def test_fused_labels_reach_the_truth_targets(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    """With ``labels=fused`` the same simulation (same sensor errors) gets a wz within
    0.04 rad/s of the truth and vx, vy no further from it than the pose labels; every other
    column is unchanged."""
    descriptor, hydro = robot
    sim = _simulate(descriptor, hydro, 180.0, 6)
    poses = sensor_table(descriptor, hydro, sim, 6)
    fused_settings = DEFAULT_SETTINGS.model_copy(update={"labels": "fused"})
    fused = sensor_table(descriptor, hydro, sim, 6, settings=fused_settings)
    others = [c for c in poses.columns if c not in LABEL_COLUMNS and not c.startswith("clean_")]
    pd.testing.assert_frame_equal(fused[others], poses[others], check_exact=True)
    assert fused["vx"].isna().equals(poses["vx"].isna())
    ok = poses["vx"].notna().to_numpy()
    error = {
        (name, c): _rms((t[c] - t[f"true_{c}"]).to_numpy()[ok])
        for name, t in (("poses", poses), ("fused", fused))
        for c in LABEL_COLUMNS
    }
    assert error["fused", "wz"] < 0.04
    assert error["fused", "wz"] < 0.5 * error["poses", "wz"]
    for c in ("vx", "vy"):
        assert error["fused", c] <= error["poses", c]


def test_label_parameters_enter_the_dataset_key() -> None:
    descriptor, hydro = MICRO
    key = dataset_key(descriptor, hydro, minutes=1.0, seed=0)
    changed = [
        {"labels": "fused"},
        {"label_smoothing_window": 0.5},
        {"label_max_gap": 0.3},
        {"label_bias_window": 60.0},
    ]
    keys = {
        dataset_key(
            descriptor,
            hydro,
            minutes=1.0,
            seed=0,
            settings=DEFAULT_SETTINGS.model_copy(update=update),
        )
        for update in changed
    }
    assert len(keys) == len(changed) and key not in keys


def test_a_robots_label_parameters_reach_its_dataset(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[SimSettings] = []

    def fake_dataset(*args: object, settings: SimSettings, **kwargs: object) -> list[object]:
        seen.append(settings)
        return []

    monkeypatch.setattr("dadyn.sim.dataset.default_dataset", fake_dataset)
    simulated_robot("microcat").recordings()
    params = {"labels": "fused", "label_smoothing_window": 0.5, "label_accelerometer": False}
    simulated_robot("microcat", params).recordings()
    assert seen[0] == DEFAULT_SETTINGS
    assert seen[1] == DEFAULT_SETTINGS.model_copy(update=params)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"label_median_window": 6}, "the label median window must be an odd number of frames"),
        ({"labels": "kalman"}, "robot.params.labels: Input should be 'poses' or 'fused'"),
        ({"labels": "fused", "data_dir": "logs"}, "labels=fused with data_dir='logs': recordings"),
    ],
)
def test_bad_label_parameters_are_refused(params: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        simulated_robot("microcat", params)


def test_a_data_dir_with_the_default_label_parameters_spelled_out_is_accepted() -> None:
    """A resolved config lists every parameter; the defaults do not count as relabelling."""
    params = simulated_robot("microcat").config.model_dump() | {"data_dir": "logs"}
    assert simulated_robot("microcat", params).config.data_dir is not None
