"""The Micro-CAT robot plugin: its descriptor, its hydrodynamics and simulated recordings."""

from __future__ import annotations

from dadyn.sim.robot import FixedSimulatedRobot
from dadyn_microcat.descriptor import MICROCAT_DESCRIPTOR
from dadyn_microcat.hydrodynamics import MICROCAT_HYDRO


class MicroCat(FixedSimulatedRobot):
    """Micro-CAT, simulated by default, or read from ``data_dir`` when it holds real logs."""

    name = "microcat"
    robot_descriptor = MICROCAT_DESCRIPTOR
    robot_hydro = MICROCAT_HYDRO
