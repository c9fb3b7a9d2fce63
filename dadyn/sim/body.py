"""The rigid body in water: mass, added mass, damping and restoring figures (Fossen's model).

Body frame: origin at the hull centre (the centre of buoyancy), x forward, y left, z up; the CG
sits ``bg`` below the origin. Generalised velocity ν = (u, v, w, p, q, r). The equations of motion
are ``M ν̇ + C(ν) ν + D(ν) ν = τ_restoring + τ_fins`` with ``M = M_RB + M_A`` constant, ``C``
built from ``M`` (Fossen 2011, Thm 3.2, so ``νᵀ C(ν) ν = 0``), ``D = D_lin + D_quad |ν|``
diagonal.

Added mass: Lamb's prolate-spheroid coefficients for a spheroid of the hull's length and diameter,
plus every fin's flat-plate added mass ``ρ π c² / 4`` per unit span along the blade normal, taken
at zero fin angle (the forward-swimming pose) and held constant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dadyn.robot import G0, RobotDescriptor
from dadyn.sim.fins import FinGeometry, fin_geometry
from dadyn.sim.params import HydroParams


def skew(a: np.ndarray) -> np.ndarray:
    """The matrix ``S(a)`` with ``S(a) b = a × b``."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def lamb_coefficients(length: float, diameter: float) -> tuple[float, float, float]:
    """Lamb's added-mass coefficients (k₁ axial, k₂ transverse, k' rotational) of a spheroid.

    Parameters
    ----------
    length, diameter
        Major axis 2a and minor axis 2b of the prolate spheroid [m], ``length ≥ diameter``.

    Returns
    -------
    tuple[float, float, float]
        ``A₁₁ = k₁ m_f``, ``A₂₂ = A₃₃ = k₂ m_f``, ``A₅₅ = A₆₆ = k' I_f`` with ``m_f`` the
        displaced mass of the spheroid and ``I_f`` its transverse moment of inertia. A sphere
        gives (0.5, 0.5, 0).
    """
    if diameter > length:
        raise ValueError(f"a prolate spheroid needs length ≥ diameter, got {length}, {diameter}")
    e2 = 1.0 - (diameter / length) ** 2
    if e2 < 1e-8:
        return 0.5, 0.5, 0.0
    e = math.sqrt(e2)
    log = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e2) / e**3 * (0.5 * log - e)
    beta0 = 1.0 / e2 - (1.0 - e2) / (2.0 * e**3) * log
    k1 = alpha0 / (2.0 - alpha0)
    k2 = beta0 / (2.0 - beta0)
    d = beta0 - alpha0
    k_rot = e2**2 * d / ((2.0 - e2) * (2.0 * e2 - (2.0 - e2) * d))
    return k1, k2, k_rot


def hull_added_mass(length: float, diameter: float, rho: float) -> np.ndarray:
    """6×6 added-mass matrix of the spheroidal hull about its centre (diagonal)."""
    a, b = length / 2.0, diameter / 2.0
    m_f = rho * 4.0 / 3.0 * math.pi * a * b * b
    i_f = m_f * (a * a + b * b) / 5.0
    k1, k2, k_rot = lamb_coefficients(length, diameter)
    return np.diag([k1 * m_f, k2 * m_f, k2 * m_f, 0.0, k_rot * i_f, k_rot * i_f])


def fin_added_mass(fins: FinGeometry, rho: float) -> np.ndarray:
    """6×6 added mass of the fin blades at zero fin angle: ``Σ ∫ m' g gᵀ dr``, ``g = (n, p × n)``.

    ``m' = ρ π c² / 4`` is a flat plate's added mass per unit span along its normal ``n``; ``p``
    runs along the blade from the root. The Gauss rule of ``fins`` is exact here (``g`` is
    linear in ``r``).
    """
    out = np.zeros((6, 6))
    for i in range(fins.n):
        n = -fins.b0[i]
        m_per_span = rho * math.pi * fins.chord[i] ** 2 / 4.0
        for r, w in zip(fins.nodes[i], fins.weights[i], strict=True):
            p = fins.root[i] - r * fins.ref[i]
            g = np.concatenate([n, np.cross(p, n)])
            out += m_per_span * w * np.outer(g, g)
    return out


def rigid_body_mass(mass: float, inertia_cg: np.ndarray, r_g: np.ndarray) -> np.ndarray:
    """Fossen's ``M_RB`` about an origin with the CG at ``r_g`` (inertia given about the CG)."""
    s = skew(r_g)
    i_o = np.diag(inertia_cg) - mass * s @ s
    m = np.zeros((6, 6))
    m[:3, :3] = mass * np.eye(3)
    m[:3, 3:] = -mass * s
    m[3:, :3] = mass * s
    m[3:, 3:] = i_o
    return m


@dataclass(frozen=True)
class BodyModel:
    """Everything the equations of motion need, as plain arrays (SI units).

    Attributes
    ----------
    mass, weight, buoyancy
        In-air mass [kg], weight W and buoyancy B [N].
    r_g
        CG in the body frame [m] (the CB is the origin).
    m_rb, m_a, m
        Rigid-body, added and total 6×6 mass matrices.
    m_inv
        ``m⁻¹``.
    d_lin, d_quad
        Diagonal linear [N·s/m, N·m·s] and quadratic [kg/m, kg·m²] damping per DOF.
    fins
        Fin geometry and blade-element quadrature.
    """

    mass: float
    weight: float
    buoyancy: float
    r_g: np.ndarray
    m_rb: np.ndarray
    m_a: np.ndarray
    m: np.ndarray
    m_inv: np.ndarray
    d_lin: np.ndarray
    d_quad: np.ndarray
    fins: FinGeometry

    def kinetic_energy(self, nu: np.ndarray) -> np.ndarray:
        """``½ νᵀ M ν`` including added mass, for one ν (6,) or many (N, 6)."""
        nu = np.asarray(nu, dtype=float)
        return 0.5 * np.einsum("...i,ij,...j->...", nu, self.m, nu)

    def potential_energy(self, r33: np.ndarray) -> np.ndarray:
        """Restoring potential energy relative to upright, from ``R[2, 2]`` (cos of the tilt)."""
        return self.weight * (-self.r_g[2]) * (1.0 - np.asarray(r33))


def quadratic_drag(descriptor: RobotDescriptor, hydro: HydroParams) -> np.ndarray:
    """Quadratic damping per DOF: ``½ ρ C_d A`` for translation, strip theory for pitch and yaw.

    Surge acts on the frontal disc ``π D²/4``, sway and heave on the side rectangle ``L·D``;
    yaw (pitch) integrates ``½ ρ C_d,y(z) D |x| x²`` along the hull: ``ρ C_d D L⁴ / 64``. Roll
    is ``hydro.roll_drag``. The fins' own drag comes from the blade elements.
    """
    length, diameter, rho = descriptor.length, descriptor.hull_diameter, hydro.rho
    cx, cy, cz = hydro.drag_coefficients
    frontal = math.pi * diameter**2 / 4.0
    side = length * diameter
    strip = rho * diameter * length**4 / 64.0
    return np.array(
        [
            0.5 * rho * cx * frontal,
            0.5 * rho * cy * side,
            0.5 * rho * cz * side,
            hydro.roll_drag,
            strip * cz,
            strip * cy,
        ]
    )


def body_model(descriptor: RobotDescriptor, hydro: HydroParams, blade_elements: int) -> BodyModel:
    """Assemble the mass, damping and restoring figures of a robot from its descriptor."""
    fins = fin_geometry(descriptor, blade_elements)
    r_g = np.array([0.0, 0.0, -hydro.bg])
    m_rb = rigid_body_mass(descriptor.mass, np.asarray(hydro.inertia, float), r_g)
    m_a = hull_added_mass(descriptor.length, descriptor.hull_diameter, hydro.rho)
    m_a = m_a + fin_added_mass(fins, hydro.rho)
    m = m_rb + m_a
    m = 0.5 * (m + m.T)
    d_lin = np.diag(m) / np.asarray(hydro.linear_damping_time, float)
    weight = descriptor.mass * G0
    return BodyModel(
        mass=descriptor.mass,
        weight=weight,
        buoyancy=hydro.buoyancy_ratio * weight,
        r_g=r_g,
        m_rb=m_rb,
        m_a=m_a,
        m=m,
        m_inv=np.linalg.inv(m),
        d_lin=d_lin,
        d_quad=quadratic_drag(descriptor, hydro),
        fins=fins,
    )
