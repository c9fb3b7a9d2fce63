"""Dimensionless velocity labels: each robot's velocities over its own fin kinematics.

A fin's tip sweeps at about ``2π f A L_f``; the advance ratio ``J = u / (2π f A L_f)`` is the
dimensionless speed of flapping propulsion, and ``wz / (2π f)`` the dimensionless yaw rate.
``fin_tip_scale`` turns a robot's *commands* on its training recordings (amplitudes,
frequencies; no labels) and its fin length into the scales (u_ref, u_ref, w_ref), so a head
trained on the source's labels divided by the source's scales predicts the target's velocity
once multiplied by the target's scales — without a single target label.
"""

from __future__ import annotations

import numpy as np

from dadyn.data.recording import Recording
from dadyn.data.schema import FIN_FREQ_COLUMN, count_fins


def fin_tip_scale(robot: str, fin_length: float, recordings: list[Recording]) -> np.ndarray:
    """(u_ref, u_ref, w_ref): mean 2π f Ā L_f [m/s] and mean 2π f [rad/s] over the samples.

    Ā is the mean amplitude over the fins at each sample and ``fin_length`` the robot's mean
    fin span L_f; means run over every sample of ``recordings``.
    """
    if not recordings:
        raise ValueError(f"robot {robot!r}: no recordings to compute a label scale")
    omega_amp: list[np.ndarray] = []
    omega: list[np.ndarray] = []
    for rec in recordings:
        t = rec.table
        n = count_fins(t.columns)
        amp = np.stack([t[f"fin{i}_amp"].to_numpy(float) for i in range(1, n + 1)], axis=1)
        if FIN_FREQ_COLUMN in t.columns:
            freq = np.repeat(t[FIN_FREQ_COLUMN].to_numpy(float)[:, None], n, axis=1)
        else:
            freq = np.stack([t[f"fin{i}_freq"].to_numpy(float) for i in range(1, n + 1)], axis=1)
        omega_amp.append((2 * np.pi * freq * amp).mean(axis=1))
        omega.append((2 * np.pi * freq).mean(axis=1))
    u_ref = float(np.mean(np.concatenate(omega_amp))) * fin_length
    w_ref = float(np.mean(np.concatenate(omega)))
    if not (u_ref > 0 and w_ref > 0):
        raise ValueError(
            f"robot {robot!r}: the fins never move in its training recordings, "
            "so no fin-tip speed scale exists"
        )
    return np.array([u_ref, u_ref, w_ref], dtype=np.float32)
