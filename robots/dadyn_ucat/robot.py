"""The U-CAT robot plugin: its descriptor, its hydrodynamics and simulated recordings."""

from __future__ import annotations

from dadyn.sim.robot import FixedSimulatedRobot
from dadyn_ucat.descriptor import UCAT_DESCRIPTOR
from dadyn_ucat.hydrodynamics import UCAT_HYDRO


class UCat(FixedSimulatedRobot):
    """U-CAT, simulated by default, or read from ``data_dir`` when it holds real logs."""

    name = "ucat"
    robot_descriptor = UCAT_DESCRIPTOR
    robot_hydro = UCAT_HYDRO
