"""The label pipelines a recording's ``vx, vy, wz`` can come from (a light module: no scipy).

``poses``: :func:`dadyn.data.labels.labels_from_poses`, everything from the camera (the
paper's). ``fused``: :func:`dadyn.data.fused_labels.fused_labels`, the camera with the gyro
and the accelerometer.
"""

from __future__ import annotations

from typing import Literal

__all__ = ["LABEL_MODES", "LabelMode"]

LabelMode = Literal["poses", "fused"]
LABEL_MODES: tuple[str, ...] = ("poses", "fused")
