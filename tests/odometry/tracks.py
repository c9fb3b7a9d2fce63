"""Known tracks for the filter's tests: a table of a constant-turn (or straight) motion and
its analytic positions."""

from __future__ import annotations

import numpy as np
import pandas as pd

from dadyn.robot import G0

RATE = 50.0
P_ATM = 101_325.0


def turn_table(
    seconds: float,
    speed: float,
    turn_rate: float,
    *,
    heading0: float = 0.3,
    depth: float = 0.5,
    start: tuple[float, float] = (1.0, -2.0),
) -> tuple[pd.DataFrame, np.ndarray]:
    """A canonical-like table (time, gyro_z, pressure, yaw, poses) of a robot moving forward at
    ``speed`` while turning at ``turn_rate``, and its analytic (N, 2) positions."""
    time = np.arange(round(seconds * RATE) + 1) / RATE
    heading = heading0 + turn_rate * time
    if turn_rate == 0:
        x = start[0] + speed * time * np.cos(heading0)
        y = start[1] + speed * time * np.sin(heading0)
    else:
        radius = speed / turn_rate
        x = start[0] + radius * (np.sin(heading) - np.sin(heading0))
        y = start[1] - radius * (np.cos(heading) - np.cos(heading0))
    table = pd.DataFrame(
        {
            "time": time,
            "gyro_z": np.full(len(time), turn_rate),
            "pressure": P_ATM + 1000.0 * G0 * depth,
            "yaw": heading,
            "pose_x": x,
            "pose_y": y,
            "pose_yaw": heading,
        }
    )
    return table, np.column_stack([x, y])
