"""Fused labels (dadyn.data.fused_labels) on synthetic motions whose velocity is known exactly."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

from dadyn.data.fused_labels import fused_labels, labels_from_table
from dadyn.data.labels import labels_from_poses

RATE = 50.0
SECONDS = 120.0


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def swim(
    *,
    wobble: float = 0.0,
    surge: float = 0.0,
    roll: float = 0.0,
    pitch: float = 0.0,
    gyro_bias: float = 0.0,
    acc_bias: float = 0.0,
    pose_noise: float = 0.002,
    seed: int = 0,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """A canonical-like table and its true ``vx, vy, wz``.

    The centre swims a circle of radius 4 m at 0.2 m/s (mean turn 0.05 rad/s), the nose
    wobbles by ``wobble`` rad at 2 Hz about the path, the surge speed oscillates by ``surge``
    m/s at 2 Hz; the body is tilted by a constant ``roll`` and ``pitch``. Camera frames on
    every second row with ``pose_noise`` m and 0.01 rad noise; gyro and accelerometer with a
    constant bias and white noise; body rates from the ZYX kinematics of the tilted, turning body.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(round(SECONDS * RATE) + 1) / RATE
    w = 2 * math.pi * 2.0
    speed = 0.2 + surge * np.sin(w * t)
    dist = 0.2 * t - surge / w * (np.cos(w * t) - 1.0)
    angle = dist / 4.0
    x, y = 4.0 * np.sin(angle), 4.0 * (1.0 - np.cos(angle))
    heading = angle + wobble * np.sin(w * t)
    yaw_rate = speed / 4.0 + wobble * w * np.cos(w * t)
    vel_world = np.column_stack([speed * np.cos(angle), speed * np.sin(angle)])
    c, s = np.cos(heading), np.sin(heading)
    truth = pd.DataFrame(
        {
            "vx": c * vel_world[:, 0] + s * vel_world[:, 1],
            "vy": -s * vel_world[:, 0] + c * vel_world[:, 1],
            "wz": yaw_rate,
        }
    )
    accel_world = np.column_stack(
        [
            surge * w * np.cos(w * t) * np.cos(angle) - speed**2 / 4.0 * np.sin(angle),
            surge * w * np.cos(w * t) * np.sin(angle) + speed**2 / 4.0 * np.cos(angle),
        ]
    )
    frame = np.arange(t.size) % 2 == 0
    pose = np.full((t.size, 3), np.nan)
    n_frames = int(frame.sum())
    pose[frame, 0] = x[frame] + pose_noise * rng.standard_normal(n_frames)
    pose[frame, 1] = y[frame] + pose_noise * rng.standard_normal(n_frames)
    yaw_seen = heading[frame] + 0.01 * rng.standard_normal(n_frames)
    pose[frame, 2] = np.arctan2(np.sin(yaw_seen), np.cos(yaw_seen))
    noise = 1e-3 * rng.standard_normal((t.size, 4))
    table = pd.DataFrame(
        {
            "time": t,
            "pose_x": pose[:, 0],
            "pose_y": pose[:, 1],
            "pose_yaw": pose[:, 2],
            "gyro_y": math.sin(roll) * math.cos(pitch) * yaw_rate + noise[:, 0],
            "gyro_z": math.cos(roll) * math.cos(pitch) * yaw_rate + gyro_bias + noise[:, 1],
            "roll": np.full(t.size, roll),
            "pitch": np.full(t.size, pitch),
            "acc_x": c * accel_world[:, 0] + s * accel_world[:, 1] + acc_bias + noise[:, 2],
            "acc_y": -s * accel_world[:, 0] + c * accel_world[:, 1] + noise[:, 3],
        }
    )
    return table, truth


def _errors(labels: pd.DataFrame, truth: pd.DataFrame) -> dict[str, float]:
    ok = labels["vx"].notna().to_numpy()
    return {c: _rms((labels[c] - truth[c]).to_numpy()[ok]) for c in ("vx", "vy", "wz")}


def test_the_yaw_rate_is_the_gyros_less_its_bias_against_the_camera() -> None:
    """With a wobble at 2 Hz the pose labels' wz (a smoothed camera rate) misses most of it;
    the fused wz is the gyro's, whose constant 0.02 rad/s bias is estimated from the camera."""
    table, truth = swim(wobble=0.05, gyro_bias=0.02)
    fused = labels_from_table(table, "fused")
    poses = labels_from_table(table, "poses")
    ok = fused["wz"].notna().to_numpy()
    wobble_rms = 0.05 * 2 * math.pi * 2.0 / math.sqrt(2)
    assert _errors(poses, truth)["wz"] > 0.5 * wobble_rms
    assert _errors(fused, truth)["wz"] < 0.002
    bias = (table["gyro_z"] - fused["wz"]).to_numpy()[ok]
    assert np.mean(bias) == pytest.approx(0.02, abs=5e-4)


def test_a_tilted_body_gives_the_heading_rate_not_the_body_z_rate() -> None:
    """Rolled by 0.3 rad and pitched by 0.2 rad, gyro_z is cos φ cos θ ≈ 94 % of the heading
    rate; the fused wz is the Euler yaw rate (g_y sin φ + g_z cos φ) / cos θ, as far off the
    truth as the gyro's white noise (1e-3 rad/s on each axis) makes it."""
    roll, pitch = 0.3, 0.2
    table, truth = swim(roll=roll, pitch=pitch)
    fused = labels_from_table(table, "fused")
    ok = fused["wz"].notna().to_numpy()
    raw = _rms((table["gyro_z"] - truth["wz"]).to_numpy()[ok])
    noise = 1e-3 / math.cos(pitch)
    assert raw > 3 * noise
    assert _errors(fused, truth)["wz"] < 1.1 * noise


def test_the_fused_heading_turns_the_wobble_into_vy() -> None:
    """The centre swims the path while the nose wobbles by 0.15 rad at 2 Hz: the true vy is
    −U sin(wobble). The pose labels rotate with a smoothed yaw and miss much of it; the fused
    heading follows it."""
    table, truth = swim(wobble=0.15, pose_noise=5e-4)
    poses = _errors(labels_from_table(table, "poses"), truth)
    fused = _errors(labels_from_table(table, "fused", accelerometer=False), truth)
    assert poses["vy"] > 0.25 * 0.2 * math.sin(0.15) / math.sqrt(2)
    assert fused["vy"] < 0.25 * poses["vy"]


def test_the_accelerometer_gives_the_surge_the_smoother_removes() -> None:
    """A 2 Hz surge oscillation of 0.02 m/s is mostly smoothed out of the camera's derivative;
    the accelerometer restores it, and its constant 0.05 m/s² bias cancels."""
    table, truth = swim(surge=0.02, acc_bias=0.05, pose_noise=5e-4)
    camera = _errors(labels_from_table(table, "fused", accelerometer=False), truth)
    both = _errors(labels_from_table(table, "fused"), truth)
    unbiased = _errors(labels_from_table(swim(surge=0.02, pose_noise=5e-4)[0], "fused"), truth)
    assert camera["vx"] > 0.5 * 0.02 / math.sqrt(2)
    assert both["vx"] < 0.2 * camera["vx"]
    assert both["vx"] == pytest.approx(unbiased["vx"], rel=1e-3)


def test_fused_labels_have_the_pose_labels_rows() -> None:
    table, _ = swim(wobble=0.05, seed=3)
    table.loc[1000:1100, ["pose_x", "pose_y", "pose_yaw"]] = np.nan
    table.loc[3001, "pose_x"] += 0.5
    poses = labels_from_table(table, "poses", smoothing_window=0.7)
    fused = labels_from_table(table, "fused", smoothing_window=0.7)
    for c in ("vx", "vy", "wz"):
        assert fused[c].isna().equals(poses["vx"].isna())
    assert poses["vx"].isna().sum() > 101


def test_poses_mode_is_labels_from_poses() -> None:
    table, _ = swim(wobble=0.05)
    expected = labels_from_poses(
        table["time"], table["pose_x"], table["pose_y"], table["pose_yaw"], max_gap=0.3
    )
    pd.testing.assert_frame_equal(labels_from_table(table, max_gap=0.3), expected)


def test_bad_input_is_one_clear_line() -> None:
    table, _ = swim()
    with pytest.raises(
        ValueError, match=re.escape("labels must be one of poses, fused, got 'ekf'")
    ):
        labels_from_table(table, "ekf")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"the table lacks acc_x, acc_y$"):
        labels_from_table(table.drop(columns=["acc_x", "acc_y"]), "fused")
    table.loc[17, "gyro_z"] = np.nan
    with pytest.raises(
        ValueError,
        match=re.escape("gyro_z must be finite on every row for fused labels (row 17 is nan)"),
    ):
        labels_from_table(table, "fused")
    args = [table[c].to_numpy() for c in table.columns]
    args[5] = args[5][:-1]
    with pytest.raises(ValueError, match=re.escape("gyro_z must be 1-D with 6001 samples")):
        fused_labels(*args)
    with pytest.raises(ValueError, match="bias_window must be positive, got 0"):
        fused_labels(*[table[c].fillna(0.0) for c in table.columns], bias_window=0.0)
