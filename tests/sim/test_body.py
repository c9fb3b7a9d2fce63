"""Mass, added mass and damping figures against tables and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dadyn.robot import RobotDescriptor
from dadyn.sim.body import body_model, hull_added_mass, lamb_coefficients, quadratic_drag
from dadyn.sim.fins import thrust_direction
from dadyn.sim.params import HydroParams

from .helpers import ROBOTS


def test_lamb_coefficients_of_a_sphere() -> None:
    assert lamb_coefficients(1.0, 1.0) == pytest.approx((0.5, 0.5, 0.0))
    assert lamb_coefficients(1.0, 0.9999) == pytest.approx((0.5, 0.5, 0.0), abs=1e-3)


@pytest.mark.parametrize(
    ("ratio", "table"),
    [
        (1.5, (0.305, 0.621, 0.094)),
        (2.0, (0.209, 0.702, 0.240)),
        (3.0, (0.122, 0.803, 0.465)),
        (5.0, (0.059, 0.895, 0.701)),
    ],
)
def test_lamb_coefficients_match_the_table(ratio: float, table: tuple[float, float, float]) -> None:
    """Lamb's k₁, k₂, k' for prolate spheroids of axis ratio a/b (Lamb, Hydrodynamics, §373)."""
    assert lamb_coefficients(ratio, 1.0) == pytest.approx(table, abs=3e-3)


def test_slender_limit() -> None:
    k1, k2, k_rot = lamb_coefficients(100.0, 1.0)
    assert k1 < 0.002
    assert k2 > 0.99
    assert k_rot > 0.97


def test_fin_added_mass_fraction_matches_the_physics_notes() -> None:
    """sim-physics: fin added mass ≈ 48 % of Micro-CAT's mass, ≈ 29 % of U-CAT's."""
    for name, expected in (("microcat", 0.48), ("ucat", 0.29)):
        descriptor, hydro = ROBOTS[name]
        body = body_model(descriptor, hydro, 4)
        hull = hull_added_mass(descriptor.length, descriptor.hull_diameter, hydro.rho)
        fins = body.m_a - hull
        assert np.trace(fins[:3, :3]) / descriptor.mass == pytest.approx(expected, abs=0.01)


def test_mass_matrix_is_symmetric_positive_definite(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    descriptor, hydro = robot
    m = body_model(descriptor, hydro, 4).m
    assert np.allclose(m, m.T)
    assert np.linalg.eigvalsh(m).min() > 0


def test_rigid_body_mass_matrix_about_the_buoyancy_centre(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    """CG at (0, 0, −BG): M_RB couples sway with roll and surge with pitch by ∓ m·BG, and the
    roll and pitch inertias grow by m·BG² (parallel axes)."""
    descriptor, hydro = robot
    m_rb = body_model(descriptor, hydro, 4).m_rb
    mbg = descriptor.mass * hydro.bg
    assert m_rb[1, 3] == pytest.approx(mbg)
    assert m_rb[0, 4] == pytest.approx(-mbg)
    assert m_rb[3, 3] == pytest.approx(hydro.inertia[0] + descriptor.mass * hydro.bg**2)
    assert m_rb[5, 5] == pytest.approx(hydro.inertia[2])


def test_roll_added_inertia_of_the_cat_layout(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    """The hull (a body of revolution) adds no roll inertia; the four fins add
    ρπc²/4 · L_f · r² · (cos² tilt + 1) with r the hull radius (closed form for this layout)."""
    descriptor, hydro = robot
    fin = descriptor.fins[0]
    r = descriptor.hull_diameter / 2
    per_span = hydro.rho * math.pi * fin.chord**2 / 4
    expected = 2 * per_span * fin.length * r**2 * (math.cos(math.radians(30.0)) ** 2 + 1.0)
    m_a = body_model(descriptor, hydro, 4).m_a
    assert m_a[3, 3] == pytest.approx(expected, rel=1e-9)


def test_surge_drag_agrees_with_public_ucat_code() -> None:
    """sim-physics: C_d ≈ 0.9 on the frontal disc gives ≈ 22 kg/m in surge [C: Xuu 22]."""
    descriptor, hydro = ROBOTS["ucat"]
    assert quadratic_drag(descriptor, hydro)[0] == pytest.approx(22.0, rel=0.02)


def test_lateral_thrust_sweeps_through_the_x_z_plane() -> None:
    """φc = 0, π/2, π, −π/2 turn both lateral fins' thrust forward, down, back and up (tilted
    with the 30° shaft), mirror images of each other."""
    descriptor, hydro = ROBOTS["ucat"]
    fins = body_model(descriptor, hydro, 4).fins
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    d = thrust_direction(fins, np.tile([0.0, math.pi / 2, math.pi, -math.pi / 2], (4, 1)).T)
    left, right = d[:, 0], d[:, 1]
    assert left == pytest.approx(
        np.array([[1, 0, 0], [0, -s, -c], [-1, 0, 0], [0, s, c]]), abs=1e-12
    )
    assert right == pytest.approx(left * [1, -1, 1], abs=1e-12)
