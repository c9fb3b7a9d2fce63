"""Fixtures of the simulator tests."""

from __future__ import annotations

import pytest

from dadyn.robot import RobotDescriptor
from dadyn.sim.params import HydroParams

from .helpers import ROBOTS


@pytest.fixture(params=sorted(ROBOTS))
def robot(request: pytest.FixtureRequest) -> tuple[RobotDescriptor, HydroParams]:
    """Each built-in robot's descriptor and hydrodynamics."""
    return ROBOTS[request.param]
