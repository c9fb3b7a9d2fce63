"""The labels of a simulated recording, and its clean labels (``clean_vx, clean_vy, clean_wz``).

The labels are the configured pipeline (:attr:`SimSettings.labels`, ``poses`` or ``fused``)
run on the simulated sensors. The clean labels are the same pipeline run on error-free inputs:
the exact poses at every camera frame (no noise, dropouts or outliers) and, for ``fused``,
the true body rates, attitude and heading-frame acceleration on the sample grid. So
``labels − clean`` is what the sensor errors do, and ``clean − true`` is the pipeline's own
limit: the motion that 30-fps frames and the smoother cannot follow.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from dadyn.data.fused_labels import labels_from_table
from dadyn.data.schema import POSE_COLUMNS
from dadyn.robot import G0, RobotDescriptor
from dadyn.sim.params import DEFAULT_SETTINGS, SimSettings
from dadyn.sim.sensors import ImuOutput, camera_rows, to_grid

if TYPE_CHECKING:
    from dadyn.sim.simulate import Simulation

__all__ = ["clean_labels", "error_free_inputs", "recording_labels"]


def recording_labels(table: pd.DataFrame, settings: SimSettings = DEFAULT_SETTINGS) -> pd.DataFrame:
    """``vx, vy, wz`` of a simulated table (poses and IMU columns) by the configured pipeline."""
    return labels_from_table(table, **settings.label_params())


def error_free_inputs(descriptor: RobotDescriptor, sim: Simulation) -> pd.DataFrame:
    """Time, exact poses at the camera frames (NaN elsewhere) and the error-free IMU columns
    that :func:`~dadyn.data.fused_labels.fused_labels` reads, on the sample grid."""
    m = sim.motion
    step = round(m.rate / descriptor.sample_rate)
    n = sim.commands.time.size
    roll, pitch, yaw = m.euler()
    exact = np.full((n, 3), np.nan)
    rows = camera_rows(n, descriptor.sample_rate, descriptor.sensors.camera.rate)
    exact[rows] = np.column_stack([m.pos[rows * step, 0], m.pos[rows * step, 1], yaw[rows * step]])
    zero = np.zeros_like(m.nu[:, 3:])
    ideal = ImuOutput(m.nu[:, 3:], m.specific_force(G0), roll, pitch, yaw, zero, zero)
    gyro = to_grid(ideal.gyro, step)[:n]
    acc = to_grid(ideal.acc_heading(G0), step)[:n]
    data = {"time": sim.commands.time, **dict(zip(POSE_COLUMNS, exact.T, strict=True))}
    data |= {
        "gyro_y": gyro[:, 1],
        "gyro_z": gyro[:, 2],
        "roll": roll[::step][:n],
        "pitch": pitch[::step][:n],
        "acc_x": acc[:, 0],
        "acc_y": acc[:, 1],
    }
    return pd.DataFrame(data)


def clean_labels(
    descriptor: RobotDescriptor, sim: Simulation, settings: SimSettings = DEFAULT_SETTINGS
) -> pd.DataFrame:
    """The labels the configured pipeline makes from error-free sensors: exact poses at every
    camera frame (no noise, dropouts or outliers) and, for ``fused`` labels, the true IMU
    signals. Columns ``vx, vy, wz``, one row per sample."""
    return recording_labels(error_free_inputs(descriptor, sim), settings)
