"""Two toy robots with a known command → velocity law, for fast end-to-end tests.

Velocity follows the fin commands through a first-order lag whose gain differs per robot, and
the IMU sees its derivative; the "small" robot is slower and noisier. Not physics: just enough
structure for the pipeline to learn something in seconds, within the physical ranges of the
built-in robots (the vertical fins 3 and 4 keep their offsets within ±0.04 rad).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from dadyn.data.recording import Recording, RecordingMeta
from dadyn.data.schema import SENSOR_COLUMNS


def toy_recording(
    robot: str, recording_id: str, split: str, *, n: int = 1500, gain: float = 1.0, seed: int = 0
) -> Recording:
    """One toy recording of ``n`` samples at 50 Hz."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 50.0
    seg = np.repeat(rng.uniform(0, 1, size=(n // 100 + 1, 4)), 100, axis=0)[:n]
    off = np.repeat(rng.uniform(-np.pi, np.pi, size=(n // 100 + 1, 4)), 100, axis=0)[:n]
    drive = np.stack(
        [
            seg[:, 0] * np.cos(off[:, 0]) + seg[:, 1] * np.cos(off[:, 1]),
            0.3 * (seg[:, 2] - seg[:, 3]),
            seg[:, 0] * np.cos(off[:, 0]) - seg[:, 1] * np.cos(off[:, 1]),
        ],
        axis=1,
    )
    v = np.zeros_like(drive)
    for i in range(1, n):
        v[i] = v[i - 1] + (gain * 0.3 * drive[i] - v[i - 1]) * 0.05
    cols: dict[str, np.ndarray] = {"time": t}
    for c in SENSOR_COLUMNS[1:]:
        cols[c] = rng.normal(0, 0.05, n)
    cols["acc_x"] += np.gradient(v[:, 0], t)
    cols["acc_y"] += np.gradient(v[:, 1], t)
    cols["gyro_z"] += v[:, 2]
    cols["pressure"] = 101325 + 9810 * (1 + 0.1 * np.sin(t / 7)) + rng.normal(0, 20, n)
    vertical = 0.04 / np.pi
    for i in range(4):
        cols[f"fin{i + 1}_amp"] = seg[:, i]
        cols[f"fin{i + 1}_offset"] = off[:, i] * (vertical if i >= 2 else 1.0)
    cols["fin_freq"] = np.repeat(rng.uniform(0.8, 1.6, size=n // 100 + 1), 100)[:n]
    cols["vx"], cols["vy"], cols["wz"] = v[:, 0], v[:, 1], v[:, 2]
    meta = RecordingMeta(robot=robot, recording_id=recording_id, sample_rate=50.0, split=split)
    return Recording(meta=meta, table=pd.DataFrame(cols))


def toy_robot_recordings(robot: str, *, gain: float, seed: int) -> list[Recording]:
    """Two training, one validation and two test recordings."""
    splits = [
        ("train-000", "train"),
        ("train-001", "train"),
        ("val-000", "val"),
        ("test-000", "test"),
        ("test-001", "test"),
    ]
    return [
        toy_recording(robot, rid, split, gain=gain, seed=seed * 100 + k)
        for k, (rid, split) in enumerate(splits)
    ]


def toy_cli_args(data_dirs: tuple[object, object], out: object) -> list[str]:
    """The options of a one-epoch ``dadyn run``/``curve`` on the toy robots' data folders."""
    return [
        "--source", "ucat",
        "--target", "microcat",
        "--epochs", "1",
        "--out", str(out),
        "--quiet",
        "-o", f"source.params.data_dir={data_dirs[0]}",
        "-o", f"target.params.data_dir={data_dirs[1]}",
        "-o", "train.batch_size=128",
    ]  # fmt: skip
