"""Robots and small helpers shared by the simulator tests."""

from __future__ import annotations

import numpy as np

from dadyn.robot import RobotDescriptor
from dadyn.sim.params import HydroParams
from dadyn_microcat import MICROCAT_DESCRIPTOR
from dadyn_microcat.hydrodynamics import MICROCAT_HYDRO
from dadyn_ucat import UCAT_DESCRIPTOR
from dadyn_ucat.hydrodynamics import UCAT_HYDRO

ROBOTS: dict[str, tuple[RobotDescriptor, HydroParams]] = {
    "ucat": (UCAT_DESCRIPTOR, UCAT_HYDRO),
    "microcat": (MICROCAT_DESCRIPTOR, MICROCAT_HYDRO),
}


def undamped(hydro: HydroParams) -> HydroParams:
    """The same robot with every damping and fin force switched off (ideal fluid, added mass)."""
    return hydro.model_copy(
        update={
            "drag_coefficients": (0.0, 0.0, 0.0),
            "roll_drag": 0.0,
            "linear_damping_time": (1e12,) * 6,
            "normal_force_coefficient": 0.0,
            "fin_flexibility": 0.0,
        }
    )


def zero_crossing_period(t: np.ndarray, x: np.ndarray) -> float:
    """Mean period of ``x`` from its upward zero crossings (linearly interpolated)."""
    i = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return float(np.mean(np.diff(tc)))
