"""``recommended``: the settings that measured best on the built-in robots (``docs/method.md``,
3 seeds, against the truth).

- ``similarity`` features and labels, standardised per robot: the label-free source-only row's
  vx error against the truth falls from 0.058 (z-scored) to 0.026 m/s.
- ``head.wz_from = gyro``: with camera-derived labels no learned yaw rate comes near the
  robot's own gyro (learned rows 0.31–0.33 rad/s from the true rate, the gyro 0.032), so
  every row passes the last sample's ``gyro_z`` through.
- the rows that need no learning (``gyro``, ``mean``, ``ridge``) beside the paper's, so that
  every table shows what the learned rows add.
"""

from __future__ import annotations

from typing import Any

from dadyn.preset import Preset


class RecommendedPreset(Preset):
    """The project's best measured estimator and transfer settings."""

    name = "recommended"
    summary = (
        "similarity scaling standardised per robot, the gyro's yaw rate, the rows that need "
        "no learning beside the paper's"
    )

    def settings(self) -> dict[str, Any]:
        return {
            "scaler": {"name": "similarity", "params": {"standardise": "per-robot"}},
            "head": {"wz_from": "gyro"},
            "rows": "paper,baselines",
        }
