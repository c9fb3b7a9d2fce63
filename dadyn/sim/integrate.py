"""The numba kernel: right-hand side of the 6-DOF fin-driven vehicle and its RK4 integration.

State ``x`` (13 + n): world position (x, y, z up) [m], unit quaternion body→world (w, x, y, z),
ν = (u, v, w, p, q, r) in the body frame, and the n servo angles θ [rad].

Commands live on the control grid (the sample rate): amplitude and offset per fin, one shared
frequency and the oscillation phase ψ = 2π∫f dt. Between ticks they are linear in time (the
phase exactly quadratic), so ``θ_cmd = A sin ψ + φc`` is continuous. At each tick the on-board
depth hold computes an offset correction for the lateral fins from the state, which the next
tick's offsets carry (one tick of latency, as on a robot).

Everything here works on plain float64 arrays and is compiled with ``@njit(cache=True)``; see
:mod:`dadyn.sim.reference` for the same right-hand side in plain numpy.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from dadyn.sim.body import BodyModel
from dadyn.sim.params import HydroParams, SimSettings

N_RIGID = 13
"""State entries before the servo angles."""

P_TAU, P_W, P_B, P_RG, P_DLIN, P_DQUAD, N_PAR = 0, 1, 2, 3, 6, 12, 18


class KernelModel(NamedTuple):
    """The body and fins as the arrays the kernel reads.

    ``par``: servo lag, W, B, r_g (3), D_lin (6), D_quad (6). ``fin_vec`` (n, 9): root, d₀,
    s × d₀. ``fin_k`` (n, 5): ``C_T ρ S L²/(2π²)``, ``flex·½ρ C_N c``, ``flex·ρπc²/4``,
    ``1/(2π J₀)``, ``∫ r dr = L²/2``. ``nodes``, ``weights`` (n, k): the span quadrature.
    """

    m: np.ndarray
    m_inv: np.ndarray
    par: np.ndarray
    fin_vec: np.ndarray
    fin_k: np.ndarray
    nodes: np.ndarray
    weights: np.ndarray


def kernel_model(body: BodyModel, hydro: HydroParams) -> KernelModel:
    """Pack a :class:`BodyModel` and the fin coefficients for the kernel."""
    fins = body.fins
    par = np.zeros(N_PAR)
    par[P_TAU] = hydro.servo_lag
    par[P_W] = body.weight
    par[P_B] = body.buoyancy
    par[P_RG : P_RG + 3] = body.r_g
    par[P_DLIN : P_DLIN + 6] = body.d_lin
    par[P_DQUAD : P_DQUAD + 6] = body.d_quad
    flex, rho = hydro.fin_flexibility, hydro.rho
    fin_k = np.column_stack(
        [
            hydro.thrust_coefficient * rho * fins.area * fins.length**2 / (2.0 * math.pi**2),
            flex * 0.5 * rho * hydro.normal_force_coefficient * fins.chord,
            flex * rho * math.pi * fins.chord**2 / 4.0,
            np.full(fins.n, 1.0 / (2.0 * math.pi * hydro.advance_ratio_zero)),
            (fins.weights * fins.nodes).sum(axis=1),
        ]
    )
    return KernelModel(
        m=np.ascontiguousarray(body.m),
        m_inv=np.ascontiguousarray(body.m_inv),
        par=par,
        fin_vec=np.ascontiguousarray(np.hstack([fins.root, fins.ref, fins.b0])),
        fin_k=np.ascontiguousarray(fin_k),
        nodes=np.ascontiguousarray(fins.nodes),
        weights=np.ascontiguousarray(fins.weights),
    )


@njit(cache=True, inline="always")
def _add_point_force(
    wrench: tuple[float, float, float, float, float, float],
    k: float,
    dx: float,
    dy: float,
    dz: float,
    rx: float,
    ry: float,
    rz: float,
) -> tuple[float, float, float, float, float, float]:
    """``wrench`` (force, moment about the origin) plus a force ``k·d`` acting at ``r``."""
    fx, fy, fz, mx, my, mz = wrench
    return (
        fx + k * dx,
        fy + k * dy,
        fz + k * dz,
        mx + k * (ry * dz - rz * dy),
        my + k * (rz * dx - rx * dz),
        mz + k * (rx * dy - ry * dx),
    )


@njit(cache=True)
def rhs(x: np.ndarray, cmd: np.ndarray, model: tuple, xdot: np.ndarray) -> None:
    """Write ``ẋ`` into ``xdot``.

    ``cmd`` (5, n): commanded fin angle and rate, cos and sin of the commanded offset, and
    ``f A_servo L_f`` (the advance-ratio scale) per fin; ``model``: a :class:`KernelModel`
    as a tuple.
    """
    m, m_inv, par, fin_vec, fin_k, nodes, weights = model
    qw, qx, qy, qz = x[3], x[4], x[5], x[6]
    u, v, w, p, q, r = x[7], x[8], x[9], x[10], x[11], x[12]
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r01 = 2.0 * (qx * qy - qw * qz)
    r02 = 2.0 * (qx * qz + qw * qy)
    r10 = 2.0 * (qx * qy + qw * qz)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    r12 = 2.0 * (qy * qz - qw * qx)
    r20 = 2.0 * (qx * qz - qw * qy)
    r21 = 2.0 * (qy * qz + qw * qx)
    r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    xdot[0] = r00 * u + r01 * v + r02 * w
    xdot[1] = r10 * u + r11 * v + r12 * w
    xdot[2] = r20 * u + r21 * v + r22 * w
    xdot[3] = -0.5 * (qx * p + qy * q + qz * r)
    xdot[4] = 0.5 * (qw * p + qy * r - qz * q)
    xdot[5] = 0.5 * (qw * q + qz * p - qx * r)
    xdot[6] = 0.5 * (qw * r + qx * q - qy * p)

    tau_lag = par[P_TAU]
    weight, buoy = par[P_W], par[P_B]
    gx, gy, gz = par[P_RG], par[P_RG + 1], par[P_RG + 2]
    fx = (buoy - weight) * r20
    fy = (buoy - weight) * r21
    fz = (buoy - weight) * r22
    mx = -weight * (gy * r22 - gz * r21)
    my = -weight * (gz * r20 - gx * r22)
    mz = -weight * (gx * r21 - gy * r20)

    n_fins = fin_vec.shape[0]
    n_el = nodes.shape[1]
    for i in range(n_fins):
        th = x[N_RIGID + i]
        thd = (cmd[0, i] - th) / tau_lag
        thdd = (cmd[1, i] - thd) / tau_lag
        xdot[N_RIGID + i] = thd
        rx, ry, rz = fin_vec[i, 0], fin_vec[i, 1], fin_vec[i, 2]
        d0x, d0y, d0z = fin_vec[i, 3], fin_vec[i, 4], fin_vec[i, 5]
        b0x, b0y, b0z = fin_vec[i, 6], fin_vec[i, 7], fin_vec[i, 8]
        k_t, k_n, k_a, k_j = fin_k[i, 0], fin_k[i, 1], fin_k[i, 2], fin_k[i, 3]
        c, s = math.cos(th), math.sin(th)
        nx, ny, nz = s * d0x - c * b0x, s * d0y - c * b0y, s * d0z - c * b0z
        ex, ey, ez = -(c * d0x + s * b0x), -(c * d0y + s * b0y), -(c * d0z + s * b0z)
        cphi, sphi, adv = cmd[2, i], cmd[3, i], cmd[4, i]
        dx = cphi * d0x + sphi * b0x
        dy = cphi * d0y + sphi * b0y
        dz = cphi * d0z + sphi * b0z
        vrx = u + q * rz - r * ry
        vry = v + r * rx - p * rz
        vrz = w + p * ry - q * rx

        u_par = vrx * dx + vry * dy + vrz * dz
        thrust = 0.0
        if adv > 1e-12:
            factor = 1.0 - u_par * k_j / adv
            if factor > 0.0:
                thrust = k_t * thd * thd * factor
        fx, fy, fz, mx, my, mz = _add_point_force(
            (fx, fy, fz, mx, my, mz), thrust, dx, dy, dz, rx, ry, rz
        )

        dn = dx * nx + dy * ny + dz * nz
        a0 = vrx * nx + vry * ny + vrz * nz - u_par * dn
        wex = q * ez - r * ey
        wey = r * ex - p * ez
        wez = p * ey - q * ex
        a1 = wex * nx + wey * ny + wez * nz - (wex * dx + wey * dy + wez * dz) * dn
        s0 = 0.0
        s1 = 0.0
        for j in range(n_el):
            rr = nodes[i, j]
            wn = rr * (thd + a1) + a0
            cj = -weights[i, j] * (k_n * wn * abs(wn) + k_a * rr * thdd)
            s0 += cj
            s1 += cj * rr
        fx += s0 * nx
        fy += s0 * ny
        fz += s0 * nz
        mx += s0 * (ry * nz - rz * ny) + s1 * (ey * nz - ez * ny)
        my += s0 * (rz * nx - rx * nz) + s1 * (ez * nx - ex * nz)
        mz += s0 * (rx * ny - ry * nx) + s1 * (ex * ny - ey * nx)
        fe = k_a * thd * thd * fin_k[i, 4]
        fx, fy, fz, mx, my, mz = _add_point_force(
            (fx, fy, fz, mx, my, mz), fe, ex, ey, ez, rx, ry, rz
        )

    a_x = m[0, 0] * u + m[0, 1] * v + m[0, 2] * w + m[0, 3] * p + m[0, 4] * q + m[0, 5] * r
    a_y = m[1, 0] * u + m[1, 1] * v + m[1, 2] * w + m[1, 3] * p + m[1, 4] * q + m[1, 5] * r
    a_z = m[2, 0] * u + m[2, 1] * v + m[2, 2] * w + m[2, 3] * p + m[2, 4] * q + m[2, 5] * r
    b_x = m[3, 0] * u + m[3, 1] * v + m[3, 2] * w + m[3, 3] * p + m[3, 4] * q + m[3, 5] * r
    b_y = m[4, 0] * u + m[4, 1] * v + m[4, 2] * w + m[4, 3] * p + m[4, 4] * q + m[4, 5] * r
    b_z = m[5, 0] * u + m[5, 1] * v + m[5, 2] * w + m[5, 3] * p + m[5, 4] * q + m[5, 5] * r
    fx -= q * a_z - r * a_y
    fy -= r * a_x - p * a_z
    fz -= p * a_y - q * a_x
    mx -= v * a_z - w * a_y + q * b_z - r * b_y
    my -= w * a_x - u * a_z + r * b_x - p * b_z
    mz -= u * a_y - v * a_x + p * b_y - q * b_x

    dl = P_DLIN
    dq = P_DQUAD
    fx -= (par[dl] + par[dq] * abs(u)) * u
    fy -= (par[dl + 1] + par[dq + 1] * abs(v)) * v
    fz -= (par[dl + 2] + par[dq + 2] * abs(w)) * w
    mx -= (par[dl + 3] + par[dq + 3] * abs(p)) * p
    my -= (par[dl + 4] + par[dq + 4] * abs(q)) * q
    mz -= (par[dl + 5] + par[dq + 5] * abs(r)) * r

    for k in range(6):
        xdot[7 + k] = (
            m_inv[k, 0] * fx
            + m_inv[k, 1] * fy
            + m_inv[k, 2] * fz
            + m_inv[k, 3] * mx
            + m_inv[k, 4] * my
            + m_inv[k, 5] * mz
        )


@njit(cache=True)
def _commands(
    k: int,
    s: float,
    dt_tick: float,
    amp: np.ndarray,
    off: np.ndarray,
    freq: np.ndarray,
    phase: np.ndarray,
    tau_lag: float,
    length: np.ndarray,
    out: np.ndarray,
) -> None:
    """Fill ``out`` (5, n) with the commands at fraction ``s`` ∈ [0, 1] of control tick ``k``
    (see :func:`rhs`); amplitude, offset and frequency are linear between ticks."""
    f0, f1 = freq[k], freq[k + 1]
    f = f0 + s * (f1 - f0)
    psi = phase[k] + 2.0 * math.pi * dt_tick * (f0 * s + 0.5 * (f1 - f0) * s * s)
    sp, cp = math.sin(psi), math.cos(psi)
    omega = 2.0 * math.pi * f
    gain = 1.0 / math.sqrt(1.0 + (omega * tau_lag) ** 2)
    for i in range(amp.shape[1]):
        a0, a1 = amp[k, i], amp[k + 1, i]
        o0, o1 = off[k, i], off[k + 1, i]
        a = a0 + s * (a1 - a0)
        o = o0 + s * (o1 - o0)
        out[0, i] = a * sp + o
        out[1, i] = (a1 - a0) / dt_tick * sp + a * omega * cp + (o1 - o0) / dt_tick
        out[2, i] = math.cos(o)
        out[3, i] = math.sin(o)
        out[4, i] = f * a * gain * length[i]


@njit(cache=True)
def _rk4_step(
    x: np.ndarray,
    h: float,
    cmd: np.ndarray,
    model: tuple,
    k1: np.ndarray,
    k2: np.ndarray,
    k3: np.ndarray,
    k4: np.ndarray,
    xt: np.ndarray,
) -> None:
    """One RK4 step of ``h`` in place, ``k1`` already holding ``ẋ`` at ``x``; ``cmd[0..2]`` are
    the commands at the start, middle and end of the step. The quaternion is renormalised."""
    n_x = x.shape[0]
    for c in range(n_x):
        xt[c] = x[c] + 0.5 * h * k1[c]
    rhs(xt, cmd[1], model, k2)
    for c in range(n_x):
        xt[c] = x[c] + 0.5 * h * k2[c]
    rhs(xt, cmd[1], model, k3)
    for c in range(n_x):
        xt[c] = x[c] + h * k3[c]
    rhs(xt, cmd[2], model, k4)
    for c in range(n_x):
        x[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c])
    norm = math.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6])
    for c in range(3, 7):
        x[c] /= norm


@njit(cache=True)
def simulate_kernel(
    x0: np.ndarray,
    amp: np.ndarray,
    off_prog: np.ndarray,
    freq: np.ndarray,
    phase: np.ndarray,
    n_sub: int,
    out_every: int,
    dt_tick: float,
    model: tuple,
    length: np.ndarray,
    lateral: np.ndarray,
    off_lo: np.ndarray,
    off_hi: np.ndarray,
    ctrl: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate a command program with RK4 and the depth hold.

    Parameters
    ----------
    x0
        Initial state (13 + n).
    amp, off_prog
        (K, n) commanded amplitudes and program offsets on the control grid.
    freq, phase
        (K,) frequency [Hz] and oscillation phase ψ [rad] on the control grid.
    n_sub
        RK4 steps per control tick.
    out_every
        Steps between output samples (``n_sub`` must be a multiple of it).
    dt_tick
        Control tick [s].
    model
        A :class:`KernelModel` as a tuple.
    length, lateral, off_lo, off_hi
        (n,) fin span, 1.0 for lateral fins, offset limits.
    ctrl
        Depth hold: kp [rad/m], kd [rad·s/m], largest correction [rad], depth reference [m].

    Returns
    -------
    states, nudot, off_applied
        States (N, 13 + n) and ν̇ (N, 6) at every ``out_every``-th step including the first, and
        the offsets the fins were commanded (K, n).
    """
    n_ticks, n_fins = amp.shape
    n_x = x0.shape[0]
    n_out = (n_ticks - 1) * (n_sub // out_every) + 1
    states = np.empty((n_out, n_x))
    nudot = np.empty((n_out, 6))
    off = np.empty_like(off_prog)
    for i in range(n_fins):
        off[0, i] = min(max(off_prog[0, i], off_lo[i]), off_hi[i])

    h = dt_tick / n_sub
    tau_lag = model[2][P_TAU]
    x = x0.copy()
    xt = np.empty(n_x)
    k1 = np.empty(n_x)
    k2 = np.empty(n_x)
    k3 = np.empty(n_x)
    k4 = np.empty(n_x)
    cmd = np.empty((3, 5, n_fins))
    kp, kd, umax, depth_ref = ctrl[0], ctrl[1], ctrl[2], ctrl[3]

    i_out = 0
    for k in range(n_ticks - 1):
        qw, qx, qy, qz = x[3], x[4], x[5], x[6]
        zdot = (
            2.0 * (qx * qz - qw * qy) * x[7]
            + 2.0 * (qy * qz + qw * qx) * x[8]
            + (1.0 - 2.0 * (qx * qx + qy * qy)) * x[9]
        )
        uc = min(max(kp * (-x[2] - depth_ref) - kd * zdot, -umax), umax)
        for i in range(n_fins):
            o = off_prog[k + 1, i] - lateral[i] * uc * math.cos(off_prog[k + 1, i])
            off[k + 1, i] = min(max(o, off_lo[i]), off_hi[i])

        _commands(k, 0.0, dt_tick, amp, off, freq, phase, tau_lag, length, cmd[0])
        for j in range(n_sub):
            _commands(k, (j + 0.5) / n_sub, dt_tick, amp, off, freq, phase, tau_lag, length, cmd[1])
            _commands(k, (j + 1.0) / n_sub, dt_tick, amp, off, freq, phase, tau_lag, length, cmd[2])
            rhs(x, cmd[0], model, k1)
            if j % out_every == 0:
                states[i_out] = x
                nudot[i_out] = k1[7:13]
                i_out += 1
            _rk4_step(x, h, cmd, model, k1, k2, k3, k4, xt)
            cmd[0] = cmd[2]

    rhs(x, cmd[0], model, k1)
    states[i_out] = x
    nudot[i_out] = k1[7:13]
    return states, nudot, off


def step_counts(settings: SimSettings, sample_rate: float, imu_rate: float) -> tuple[int, int]:
    """RK4 steps per control tick and per output sample for these rates.

    The integration rate is the smallest multiple of both the output (IMU) rate and the sample
    rate that reaches ``settings.rate``.
    """
    for name, rate in (("sample rate", sample_rate), ("IMU rate", imu_rate)):
        if abs(rate - round(rate)) > 1e-9:
            raise ValueError(f"the simulator needs an integer {name}, got {rate}")
    fs, fi = round(sample_rate), round(imu_rate)
    base = math.lcm(fs, fi)
    rate = base * math.ceil(settings.rate / base - 1e-9)
    return rate // fs, rate // fi
