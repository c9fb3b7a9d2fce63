"""The right-hand side of the vehicle in plain numpy matrix form, to check the numba kernel.

This writes the model the way the textbook does, with rotation matrices from
:mod:`scipy.spatial.transform`, the 6×6 Coriolis matrix ``C(ν)`` (Fossen 2011, Thm 3.2) and
each blade element's force and moment as vectors, so a slip in the kernel's unrolled scalar
algebra shows up as a disagreement. It is slow and is not used to simulate.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from dadyn.sim.body import BodyModel, skew
from dadyn.sim.params import HydroParams


def coriolis_matrix(m: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """``C(ν)`` from a symmetric 6×6 mass matrix (skew-symmetric: ``νᵀ C ν = 0``)."""
    a = m[:3, :3] @ nu[:3] + m[:3, 3:] @ nu[3:]
    b = m[3:, :3] @ nu[:3] + m[3:, 3:] @ nu[3:]
    c = np.zeros((6, 6))
    c[:3, 3:] = -skew(a)
    c[3:, :3] = -skew(a)
    c[3:, 3:] = -skew(b)
    return c


def rhs_reference(
    x: np.ndarray,
    th_cmd: np.ndarray,
    thd_cmd: np.ndarray,
    offset: np.ndarray,
    amp: np.ndarray,
    freq: float,
    body: BodyModel,
    hydro: HydroParams,
) -> np.ndarray:
    """``ẋ`` for state ``x`` under fin commands (angle, rate, offset, amplitude) at ``freq``."""
    fins = body.fins
    quat = x[3:7]
    rot = Rotation.from_quat([quat[1], quat[2], quat[3], quat[0]]).as_matrix()
    nu = x[7:13]
    vel, omega = nu[:3], nu[3:]
    theta = x[13:]
    xdot = np.zeros_like(x)
    xdot[:3] = rot @ vel
    w0, v0 = quat[0], quat[1:]
    xdot[3] = -0.5 * v0 @ omega
    xdot[4:7] = 0.5 * (w0 * omega + np.cross(v0, omega))

    up = rot.T @ np.array([0.0, 0.0, 1.0])
    tau = np.zeros(6)
    tau[:3] = (body.buoyancy - body.weight) * up
    tau[3:] = np.cross(body.r_g, -body.weight * up)

    lag = hydro.servo_lag
    rho, flex = hydro.rho, hydro.fin_flexibility
    for i in range(fins.n):
        thd = (th_cmd[i] - theta[i]) / lag
        thdd = (thd_cmd[i] - thd) / lag
        xdot[13 + i] = thd
        shaft, d0, root = fins.shaft[i], fins.ref[i], fins.root[i]
        d_bar = Rotation.from_rotvec(shaft * offset[i]).apply(d0)
        span = -Rotation.from_rotvec(shaft * theta[i]).apply(d0)
        normal = np.cross(shaft, span)

        v_root = vel + np.cross(omega, root)
        a_servo = amp[i] / math.sqrt(1.0 + (2.0 * math.pi * freq * lag) ** 2)
        tip = freq * a_servo * fins.length[i]
        thrust = 0.0
        if tip > 1e-12:
            j = (v_root @ d_bar) / (2.0 * math.pi * tip)
            mean = (
                hydro.thrust_coefficient
                * rho
                * fins.area[i]
                * tip**2
                * max(0.0, 1.0 - j / hydro.advance_ratio_zero)
            )
            thrust = mean * thd**2 / (0.5 * (2.0 * math.pi * freq * a_servo) ** 2)
        tau[:3] += thrust * d_bar
        tau[3:] += np.cross(root, thrust * d_bar)

        c = fins.chord[i]
        for r, wgt in zip(fins.nodes[i], fins.weights[i], strict=True):
            point = root + r * span
            v_pt = vel + np.cross(omega, point)
            v_pt = v_pt - (v_pt @ d_bar) * d_bar
            wn = r * thd + v_pt @ normal
            drag = 0.5 * rho * hydro.normal_force_coefficient * c * wn * abs(wn)
            m_span = rho * math.pi * c * c / 4.0
            force = -flex * wgt * (drag * normal + m_span * r * (thdd * normal - thd**2 * span))
            tau[:3] += force
            tau[3:] += np.cross(point, force)

    damping = (body.d_lin + body.d_quad * np.abs(nu)) * nu
    tau -= coriolis_matrix(body.m, nu) @ nu + damping
    xdot[7:13] = np.linalg.solve(body.m, tau)
    return xdot
