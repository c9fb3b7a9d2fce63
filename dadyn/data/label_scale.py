"""Dimensionless velocity labels: each robot's velocities over its own fin kinematics.

A fin's tip sweeps at about ``2π f A L_f``; the advance ratio ``J = u / (2π f A L_f)`` is the
dimensionless speed of flapping propulsion, and ``wz / (2π f)`` the dimensionless yaw rate.
``fin_tip_scale`` turns a robot's *commands* on its training recordings (amplitudes,
frequencies; no labels) and its fin length into the scales (u_ref, u_ref, w_ref), so a head
trained on the source's labels divided by the source's scales predicts the target's velocity
once multiplied by the target's scales — without a single target label.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from dadyn.data.recording import Recording
from dadyn.data.scaler import scaler_input
from dadyn.errors import DadynError


def fin_tip_speeds(
    robot: str, fin_length: float, commands: Mapping[str, tuple[np.ndarray, np.ndarray]]
) -> tuple[float, float]:
    """(u_ref, w_ref): mean 2π f Ā L_f [m/s] and mean 2π f [rad/s] over the samples.

    ``commands`` maps each recording to its fins' amplitudes and frequencies, each (N × fins);
    Ā is the mean amplitude over the fins at each sample and ``fin_length`` the robot's mean
    fin span L_f; means run over every sample of every recording.

    Raises
    ------
    DadynError
        A recording whose frequency is zero throughout, or fins that never move at all.
    """
    if not commands:
        raise DadynError(f"robot {robot!r}: no recordings to compute a label scale")
    omega_amp: list[np.ndarray] = []
    omega: list[np.ndarray] = []
    for rid, (amp, freq) in commands.items():
        if not (freq > 0).any():
            raise DadynError(
                f"robot {robot!r}: recording {rid!r} has fin frequency 0 throughout, so it has "
                "no fin-tip speed to scale by; drop it from the training split, or use a scaler "
                "that needs no fin kinematics (zscore)"
            )
        omega_amp.append((2 * np.pi * freq * amp).mean(axis=1))
        omega.append((2 * np.pi * freq).mean(axis=1))
    u_ref = float(np.mean(np.concatenate(omega_amp))) * fin_length
    w_ref = float(np.mean(np.concatenate(omega)))
    if not (u_ref > 0 and w_ref > 0):
        raise DadynError(
            f"robot {robot!r}: the fins never move in its training recordings, "
            "so no fin-tip speed scale exists"
        )
    return u_ref, w_ref


def fin_tip_scale(robot: str, fin_length: float, recordings: list[Recording]) -> np.ndarray:
    """The label divisor (u_ref, u_ref, w_ref) of :func:`fin_tip_speeds` over ``recordings``."""
    if not recordings:
        raise DadynError(f"robot {robot!r}: no recordings to compute a label scale")
    inp = scaler_input(robot, recordings)
    commands = {rid: inp.fin_commands(rid) for rid in inp.recordings}
    u_ref, w_ref = fin_tip_speeds(robot, fin_length, commands)
    return np.array([u_ref, u_ref, w_ref], dtype=np.float32)
