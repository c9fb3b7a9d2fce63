"""``recommended``: the settings that measured best on the built-in robots against the truth
(``docs/method.md``, "The recommended preset", 3 seeds, each setting beside the paper's):

- ``similarity`` features and labels, standardised per robot: the label-free source-only row's
  vx error against the truth falls from 0.058 (z-scored) to 0.026 m/s.
- ``labels = fused`` on both built-in robots: the camera's track fused with the gyro and the
  accelerometer (``dadyn.data.fused_labels``) instead of the camera alone, whose smoothed yaw
  rate lags the robot's by 0.33 rad/s. A robot given by ``--source``/``--target`` starts from
  its own defaults (a data-folder robot keeps the labels it was imported with: ``dadyn import
  --labels fused``).
- ``last_sample`` on the baselines' and the autoencoder's encoder, and ``head.wz_from =
  gyro-residual``: the window's last state beside the pooled features, and a yaw rate that is
  the last ``gyro_z`` plus a learned residual (target-only wz 0.020 rad/s against the truth, the
  raw gyro 0.032).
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
        "similarity scaling standardised per robot, fused labels, the window's last sample, "
        "a gyro-anchored yaw rate, the rows that need no learning beside the paper's"
    )

    def settings(self) -> dict[str, Any]:
        return {
            "source": {"params": {"labels": "fused"}},
            "target": {"params": {"labels": "fused"}},
            "scaler": {"name": "similarity", "params": {"standardise": "per-robot"}},
            "encoder": {"params": {"last_sample": True}},
            "baseline_encoder": {"params": {"last_sample": True}},
            "head": {"wz_from": "gyro-residual"},
            "rows": "paper,baselines",
        }
