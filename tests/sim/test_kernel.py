"""The numba kernel's right-hand side against the numpy matrix-form reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dadyn.robot import RobotDescriptor
from dadyn.sim.integrate import N_RIGID, rhs
from dadyn.sim.params import HydroParams
from dadyn.sim.reference import coriolis_matrix, rhs_reference
from dadyn.sim.simulate import vehicle


@pytest.mark.parametrize("seed", range(5))
def test_kernel_matches_reference(robot: tuple[RobotDescriptor, HydroParams], seed: int) -> None:
    descriptor, hydro = robot
    body, km = vehicle(descriptor, hydro, 4)
    rng = np.random.default_rng(seed)
    n = descriptor.n_fins
    x = rng.normal(size=N_RIGID + n)
    x[3:7] /= np.linalg.norm(x[3:7])
    th_cmd, thd_cmd = rng.normal(size=n), 5 * rng.normal(size=n)
    offset, amp = rng.uniform(-math.pi, math.pi, n), rng.uniform(0, 1.2, n)
    freq = 1.7
    adv = freq * amp / math.sqrt(1 + (2 * math.pi * freq * hydro.servo_lag) ** 2) * body.fins.length
    out = np.empty_like(x)
    cmd = np.vstack([th_cmd, thd_cmd, np.cos(offset), np.sin(offset), adv])
    rhs(x, cmd, tuple(km), out)
    ref = rhs_reference(x, th_cmd, thd_cmd, offset, amp, freq, body, hydro)
    assert out == pytest.approx(ref, rel=1e-10, abs=1e-12)


def test_coriolis_matrix_does_no_work(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    descriptor, hydro = robot
    body, _ = vehicle(descriptor, hydro, 4)
    rng = np.random.default_rng(0)
    for _ in range(10):
        nu = rng.normal(size=6)
        c = coriolis_matrix(body.m, nu)
        assert nu @ c @ nu == pytest.approx(0.0, abs=1e-12)
        assert c == pytest.approx(-c.T)
