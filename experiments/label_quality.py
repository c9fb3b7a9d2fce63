"""How far each label pipeline is from the true velocity on the built-in robots' test recordings.

For each robot, the three test recordings of its default dataset (``seed``; the same recordings
``dadyn run`` tests on), simulated once; every row of the table is one way of labelling them,
scored by the RMSE against ``true_vx, true_vy, true_wz`` on the rows that have both, averaged
over the three recordings::

    python experiments/label_quality.py --robots ucat,microcat --seed 0

Rows: the pose labels (the paper's pipeline, the default) at three smoothing windows; the clean
labels (the pose pipeline on exact poses at every frame: its bandwidth floor); the raw
``gyro_z`` and the gyro's Euler yaw rate (wz only); the fused labels (``labels=fused``) at their
defaults and with one parameter changed; and, to tell which sensor limits the fused labels,
the fused pipeline with error-free IMU signals (camera errors only), with exact poses (IMU
errors only), with exact poses and an accelerometer whose only error is the roll and pitch
estimate's (the IMU's draw of the recording, replayed), and on error-free sensors (its own
floor: the ``clean_*`` of ``labels=fused``).
The simulator itself is not changed.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from dadyn.data.fused_labels import FUSED_INPUTS, labels_from_table
from dadyn.data.schema import LABEL_COLUMNS, POSE_COLUMNS
from dadyn.robot import G0
from dadyn.sim.dataset import dataset_plan
from dadyn.sim.labels import error_free_inputs
from dadyn.sim.params import DEFAULT_SENSOR_MODEL, DEFAULT_SETTINGS, SimSettings
from dadyn.sim.robot import simulated_robot
from dadyn.sim.scenarios import make_program
from dadyn.sim.sensors import ImuOutput, simulate_imu, to_grid
from dadyn.sim.simulate import sensor_table, simulate_motion, streams

Labeller = Callable[[pd.DataFrame, pd.DataFrame], pd.DataFrame]
"""(the recording's table, its error-free inputs) → ``vx, vy, wz``. The error-free inputs
also hold ``tilted_acc_x, tilted_acc_y``: the true specific force rotated into the heading
frame with the *estimated* roll and pitch, i.e. the accelerometer with only the attitude
estimate's error."""


def _settings(**update: object) -> SimSettings:
    return DEFAULT_SETTINGS.model_copy(update=update)


def _pipeline(settings: SimSettings, poses: str = "noisy", imu: str = "noisy") -> Labeller:
    """The pipeline of ``settings`` on the noisy or exact poses and IMU signals."""

    def label(table: pd.DataFrame, exact: pd.DataFrame) -> pd.DataFrame:
        mixed = table[["time", *POSE_COLUMNS, *FUSED_INPUTS]].copy()
        if poses == "exact":
            mixed[list(POSE_COLUMNS)] = exact[list(POSE_COLUMNS)]
        if imu == "exact":
            mixed[list(FUSED_INPUTS)] = exact[list(FUSED_INPUTS)]
        if imu == "attitude":
            mixed[["acc_x", "acc_y"]] = exact[["tilted_acc_x", "tilted_acc_y"]].to_numpy()
        return labels_from_table(mixed, **settings.label_params())

    return label


def _rate(euler: bool) -> Labeller:
    """wz only: ``gyro_z``, or the Euler yaw rate (g_y sin φ + g_z cos φ) / cos θ."""

    def label(table: pd.DataFrame, exact: pd.DataFrame) -> pd.DataFrame:
        wz = table["gyro_z"].to_numpy()
        if euler:
            phi, theta = table["roll"].to_numpy(), table["pitch"].to_numpy()
            wz = (table["gyro_y"].to_numpy() * np.sin(phi) + wz * np.cos(phi)) / np.cos(theta)
        nan = np.full(len(table), np.nan)
        return pd.DataFrame({"vx": nan, "vy": nan, "wz": wz})

    return label


FUSED = _settings(labels="fused")
ROWS: tuple[tuple[str, str, Labeller], ...] = (
    ("poses", "default (smoothing 0.7 s)", _pipeline(DEFAULT_SETTINGS)),
    ("poses", "smoothing 0.5 s", _pipeline(_settings(label_smoothing_window=0.5))),
    ("poses", "smoothing 1.0 s", _pipeline(_settings(label_smoothing_window=1.0))),
    ("clean (poses)", "exact poses, every frame", _pipeline(DEFAULT_SETTINGS, "exact", "exact")),
    ("gyro_z", "raw", _rate(euler=False)),
    ("gyro", "Euler yaw rate, no bias fit", _rate(euler=True)),
    ("fused", "default (bias 30 s, accelerometer)", _pipeline(FUSED)),
    ("fused", "no accelerometer", _pipeline(_settings(labels="fused", label_accelerometer=False))),
    ("fused", "bias window 10 s", _pipeline(_settings(labels="fused", label_bias_window=10.0))),
    ("fused", "bias window 120 s", _pipeline(_settings(labels="fused", label_bias_window=120.0))),
    ("fused", "smoothing 0.5 s", _pipeline(_settings(labels="fused", label_smoothing_window=0.5))),
    ("fused", "smoothing 1.0 s", _pipeline(_settings(labels="fused", label_smoothing_window=1.0))),
    ("fused", "smoothing 1.5 s", _pipeline(_settings(labels="fused", label_smoothing_window=1.5))),
    ("fused", "error-free IMU (camera errors only)", _pipeline(FUSED, "noisy", "exact")),
    ("fused", "exact poses (IMU errors only)", _pipeline(FUSED, "exact", "noisy")),
    ("fused", "exact poses, attitude error only", _pipeline(FUSED, "exact", "attitude")),
    ("clean (fused)", "error-free sensors", _pipeline(FUSED, "exact", "exact")),
)


def held_out_recordings(
    robot: str, seed: int, minutes: float
) -> list[tuple[pd.DataFrame, pd.DataFrame]]:
    """Per test recording of ``robot``'s default dataset: its canonical table (default
    settings, as the cache holds it) and its error-free inputs."""
    plugin = simulated_robot(robot)
    d, h = plugin.descriptor(), plugin.hydrodynamics()
    out = []
    for planned in dataset_plan(minutes, seed, robot=d.name):
        if planned.split != "test":
            continue
        program = make_program(
            planned.scenario, d, duration=60.0 * planned.minutes, seed=planned.program_seed
        )
        commands = program.commands(d.sample_rate, d.n_fins)
        yaw0 = float(streams(planned.seed)["initial"].uniform(-math.pi, math.pi))
        sim = simulate_motion(d, h, commands, yaw=yaw0)
        exact = error_free_inputs(d, sim)
        imu = simulate_imu(
            sim.motion, d.sensors.imu, DEFAULT_SENSOR_MODEL, streams(planned.seed)["imu"]
        )
        tilted = ImuOutput(
            imu.gyro,
            sim.motion.specific_force(G0),
            imu.roll,
            imu.pitch,
            imu.yaw,
            imu.gyro_bias,
            imu.acc_bias,
        )
        acc = to_grid(tilted.acc_heading(G0), round(sim.motion.rate / d.sample_rate))
        exact["tilted_acc_x"], exact["tilted_acc_y"] = acc[: len(exact), 0], acc[: len(exact), 1]
        out.append((sensor_table(d, h, sim, planned.seed), exact))
    return out


def rmse(labels: pd.DataFrame, table: pd.DataFrame) -> dict[str, float]:
    """RMSE of each label against ``true_*`` on the rows where both are finite (NaN if none)."""
    out = {}
    for c in LABEL_COLUMNS:
        error = (labels[c] - table[f"true_{c}"]).to_numpy()
        error = error[np.isfinite(error)]
        out[c] = float(np.sqrt(np.mean(error**2))) if error.size else math.nan
    return out


def quality(robot: str, seed: int, minutes: float) -> list[dict[str, object]]:
    """One row per entry of :data:`ROWS`: the mean over the test recordings of each RMSE."""
    recordings = held_out_recordings(robot, seed, minutes)
    truth_std = {
        c: float(np.mean([t[f"true_{c}"].std() for t, _ in recordings])) for c in LABEL_COLUMNS
    }
    rows = []
    for labels, variant, label in ROWS:
        scores = [rmse(label(table, exact), table) for table, exact in recordings]
        row: dict[str, object] = {"robot": robot, "labels": labels, "variant": variant}
        row |= {c: float(np.mean([s[c] for s in scores])) for c in LABEL_COLUMNS}
        rows.append(row)
    rows.append({"robot": robot, "labels": "std of the truth", "variant": "", **truth_std})
    return rows


def markdown(rows: Sequence[dict[str, object]]) -> str:
    """The rows as a markdown table, RMSEs to 4 decimals."""
    lines = [
        "| robot | labels | variant | vx [m/s] | vy [m/s] | wz [rad/s] |",
        "|---|---|---|---:|---:|---:|",
    ]
    for r in rows:
        values = {c: float(r[c]) for c in LABEL_COLUMNS}  # type: ignore[arg-type]
        cells = ["–" if math.isnan(v) else f"{v:.4f}" for v in values.values()]
        lines.append(f"| {r['robot']} | {r['labels']} | {r['variant']} | {' | '.join(cells)} |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Print the table of label errors against the truth."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", default="ucat,microcat", help="comma-separated robots")
    parser.add_argument("--seed", type=int, default=0, help="the default dataset's seed")
    parser.add_argument(
        "--minutes", type=float, default=20.0, help="its training minutes (the plan's size)"
    )
    args = parser.parse_args(argv)
    rows = [
        row
        for robot in args.robots.split(",")
        for row in quality(robot.strip(), args.seed, args.minutes)
    ]
    print(markdown(rows))


if __name__ == "__main__":
    main()
