"""The U-CAT robot plugin: its descriptor, its hydrodynamics and simulated recordings."""

from __future__ import annotations

from dadyn.robot import RobotDescriptor
from dadyn.sim.params import HydroParams
from dadyn.sim.robot import SimulatedRobot
from dadyn_ucat.descriptor import UCAT_DESCRIPTOR
from dadyn_ucat.hydrodynamics import UCAT_HYDRO


class UCat(SimulatedRobot):
    """U-CAT, simulated by default, or read from ``data_dir`` when it holds real logs."""

    name = "ucat"

    def descriptor(self) -> RobotDescriptor:
        return UCAT_DESCRIPTOR

    def hydrodynamics(self) -> HydroParams:
        return UCAT_HYDRO
