"""The Micro-CAT robot plugin: its descriptor, its hydrodynamics and simulated recordings."""

from __future__ import annotations

from dadyn.robot import RobotDescriptor
from dadyn.sim.params import HydroParams
from dadyn.sim.robot import SimulatedRobot
from dadyn_microcat.descriptor import MICROCAT_DESCRIPTOR
from dadyn_microcat.hydrodynamics import MICROCAT_HYDRO


class MicroCat(SimulatedRobot):
    """Micro-CAT, simulated by default, or read from ``data_dir`` when it holds real logs."""

    name = "microcat"

    def descriptor(self) -> RobotDescriptor:
        return MICROCAT_DESCRIPTOR

    def hydrodynamics(self) -> HydroParams:
        return MICROCAT_HYDRO
