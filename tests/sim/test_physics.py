"""Physics laws the simulated vehicle must obey, each checked against an independent computation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from dadyn.robot import G0, RobotDescriptor
from dadyn.sim.body import lamb_coefficients
from dadyn.sim.calibrate import closed_form_speed
from dadyn.sim.params import HydroParams, SimSettings
from dadyn.sim.scenarios import make_program, steady_program
from dadyn.sim.simulate import Simulation, initial_state, simulate_motion, vehicle

from .helpers import undamped, zero_crossing_period

NO_DEPTH_HOLD = SimSettings(depth_kp=0.0, depth_kd=0.0)


def _run(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    *,
    seconds: float,
    amp: float | tuple[float, ...] = 0.0,
    offset: float | tuple[float, ...] = 0.0,
    freq: float = 1.0,
    nu0: np.ndarray | None = None,
    euler0: tuple[float, float] = (0.0, 0.0),
    settings: SimSettings = NO_DEPTH_HOLD,
) -> Simulation:
    program = steady_program(
        descriptor, duration=seconds, amp=amp, offset=offset, freq=freq, ramp=1.0
    )
    commands = program.commands(descriptor.sample_rate, descriptor.n_fins)
    body, _ = vehicle(descriptor, hydro, settings.blade_elements)
    x0 = initial_state(body, commands, depth=1.0)
    roll, pitch = euler0
    cr, sr, cp, sp = (
        math.cos(roll / 2),
        math.sin(roll / 2),
        math.cos(pitch / 2),
        math.sin(pitch / 2),
    )
    x0[3:7] = [cr * cp, sr * cp, cr * sp, -sr * sp]
    if nu0 is not None:
        x0[7:13] = nu0
    return simulate_motion(descriptor, hydro, commands, settings=settings, x0=x0)


def test_at_rest_and_neutrally_buoyant_nothing_moves(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    descriptor, hydro = robot
    assert hydro.buoyancy_ratio == 1.0
    sim = _run(descriptor, hydro, seconds=20.0)
    m = sim.motion
    assert np.abs(m.pos - m.pos[0]).max() < 1e-12
    assert np.abs(m.quat - m.quat[0]).max() < 1e-12
    assert np.abs(m.nu).max() < 1e-12


def test_mirrored_lateral_commands_give_no_yaw(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    """Equal commands on the two lateral fins (vertical fins idle): the motion stays in the x–z
    plane of symmetry to rounding."""
    descriptor, hydro = robot
    a = 0.8 * descriptor.fins[0].amplitude_range[1]
    sim = _run(descriptor, hydro, seconds=30.0, amp=(a, a, 0.0, 0.0), offset=(0.4, 0.4, 0.0, 0.0))
    m = sim.motion
    roll, _, yaw = m.euler()
    assert np.abs(m.nu[:, 0]).max() > 0.02
    assert np.abs(yaw).max() < 1e-9
    assert np.abs(roll).max() < 1e-9
    assert np.abs(m.pos[:, 1]).max() < 1e-9


def test_mirrored_commands_with_vertical_fins_give_little_mean_yaw_rate(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    """With the vertical fins on too, the mirror image of the motion is that of the vertical
    fins half a cycle out of phase with the lateral ones, a different command: the two fin
    pairs' oscillations interact (Coriolis terms) into a small mean yaw rate. It must stay
    well under the yaw rate of the same gait with one lateral fin idle."""
    descriptor, hydro = robot
    a = 0.8 * descriptor.fins[0].amplitude_range[1]
    f = 1.6
    straight = _run(descriptor, hydro, seconds=40.0, amp=a, freq=f).motion
    turning = _run(descriptor, hydro, seconds=40.0, amp=(0.0, a, a, a), freq=f).motion
    last = straight.time >= straight.time[-1] - math.floor(10 * f) / f
    straight_rate = abs(straight.nu[last, 5].mean())
    turn_rate = abs(turning.nu[last, 5].mean())
    assert turn_rate > 0.05
    assert straight_rate < 0.1 * turn_rate


def _lamb_a11(descriptor: RobotDescriptor, rho: float) -> float:
    k1, _, _ = lamb_coefficients(descriptor.length, descriptor.hull_diameter)
    volume = 4.0 / 3.0 * math.pi * (descriptor.length / 2) * (descriptor.hull_diameter / 2) ** 2
    return k1 * rho * volume


def _closed_form_speed(
    descriptor: RobotDescriptor, hydro: HydroParams, amp: float, f: float
) -> float:
    """Mean thrust T̄ = C_T ρ S (f A L)² (1 − J/J₀)₊ of every fin equals surge drag."""
    a_servo = amp / math.sqrt(1.0 + (2 * math.pi * f * hydro.servo_lag) ** 2)
    x_uu = 0.5 * hydro.rho * hydro.drag_coefficients[0] * math.pi * descriptor.hull_diameter**2 / 4
    x_u = (descriptor.mass + _lamb_a11(descriptor, hydro.rho)) / hydro.linear_damping_time[0]

    def excess(u: float) -> float:
        thrust = 0.0
        for fin in descriptor.fins:
            tip = f * a_servo * fin.length
            j = u / (2 * math.pi * tip)
            coef = hydro.thrust_coefficient * hydro.rho * fin.area
            thrust += coef * tip**2 * max(0.0, 1 - j / hydro.advance_ratio_zero)
        return thrust - x_u * u - x_uu * u * u

    return brentq(excess, 0.0, 10.0)


@pytest.mark.parametrize(("amp_frac", "f_frac"), [(0.5, 0.25), (1.0, 1.0)])
def test_calibration_closed_form_speed_matches_the_independent_balance(
    robot: tuple[RobotDescriptor, HydroParams], amp_frac: float, f_frac: float
) -> None:
    """The docs' "closed form" column (body model, fin geometry) equals the balance above."""
    descriptor, hydro = robot
    fin = descriptor.fins[0]
    amp = amp_frac * fin.amplitude_range[1]
    f = fin.frequency_range[0] + f_frac * (fin.frequency_range[1] - fin.frequency_range[0])
    assert closed_form_speed(descriptor, hydro, amp, f) == pytest.approx(
        _closed_form_speed(descriptor, hydro, amp, f), rel=1e-9
    )


def _cycle_mean_speed(sim: Simulation, f: float, cycles: int = 20) -> float:
    m = sim.motion
    last = m.time >= m.time[-1] - cycles / f
    return float(m.nu[last, 0].mean())


@pytest.mark.parametrize(("amp_frac", "f_frac"), [(0.6, 0.4), (0.8, 0.6)])
def test_steady_speed_matches_thrust_drag_balance(
    robot: tuple[RobotDescriptor, HydroParams], amp_frac: float, f_frac: float
) -> None:
    """With the oscillating blade forces off, the cycle-mean speed is the root of T̄(u) = D(u).

    (Without the blade forces nothing but linear damping resists the hull's Munk moment, and
    straight swimming turns unstable above about 0.3 m/s for U-CAT, 0.2 m/s for Micro-CAT; the
    full model is checked at top speed below.)
    """
    descriptor, hydro = robot
    fin = descriptor.fins[0]
    amp = amp_frac * fin.amplitude_range[1]
    f = fin.frequency_range[0] + f_frac * (fin.frequency_range[1] - fin.frequency_range[0])
    mean_only = hydro.model_copy(update={"fin_flexibility": 0.0})
    sim = _run(descriptor, mean_only, seconds=80.0, amp=amp, freq=f)
    assert np.abs(sim.motion.pos[:, 1]).max() < 1e-3
    assert _cycle_mean_speed(sim, f) == pytest.approx(
        _closed_form_speed(descriptor, hydro, amp, f), rel=0.01
    )


def test_full_model_loses_little_speed_to_fin_oscillation(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    """With the blade forces on, the body's fin-frequency motion costs speed, but under 20 %."""
    descriptor, hydro = robot
    fin = descriptor.fins[0]
    amp, f = fin.amplitude_range[1], fin.frequency_range[1]
    u = _cycle_mean_speed(_run(descriptor, hydro, seconds=80.0, amp=amp, freq=f), f)
    u0 = _closed_form_speed(descriptor, hydro, amp, f)
    assert 0.8 * u0 < u <= 1.001 * u0


def _energy(sim: Simulation) -> np.ndarray:
    """Mechanical energy per sample: ``½ νᵀ M ν`` plus the restoring potential."""
    m, body = sim.motion, sim.body
    return body.kinetic_energy(m.nu) + body.potential_energy(m.rotation()[:, 2, 2])


def test_energy_of_pure_surge_is_half_total_mass_u_squared(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    """``½ νᵀ M ν`` of pure surge is ½ (m + A₁₁) u², A₁₁ from Lamb's k₁ and the hull volume."""
    descriptor, hydro = robot
    body, _ = vehicle(descriptor, hydro, NO_DEPTH_HOLD.blade_elements)
    u = 0.3
    expected = 0.5 * (descriptor.mass + _lamb_a11(descriptor, hydro.rho)) * u * u
    energy = body.kinetic_energy(np.array([u, 0.0, 0.0, 0.0, 0.0, 0.0]))
    assert float(energy) == pytest.approx(expected, rel=1e-12)


def test_restoring_potential_is_weight_times_bg_times_one_minus_cos_tilt(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    descriptor, hydro = robot
    body, _ = vehicle(descriptor, hydro, NO_DEPTH_HOLD.blade_elements)
    tilt = np.radians([0.0, 10.0, 90.0])
    expected = descriptor.mass * G0 * hydro.bg * (1.0 - np.cos(tilt))
    np.testing.assert_allclose(body.potential_energy(np.cos(tilt)), expected, rtol=1e-12)


@pytest.mark.parametrize(
    ("nu0", "per_length", "tol"),
    [
        ((0.4, 0.0, 0.0, 0.0, 0.0, 0.0), False, 1e-12),
        ((0.2, 0.1, -0.1, 0.4, -0.2, 0.3), True, 1e-10),
    ],
    ids=["pure-surge", "tumbling"],
)
def test_with_thrust_cut_mechanical_energy_only_decreases(
    robot: tuple[RobotDescriptor, HydroParams],
    nu0: tuple[float, ...],
    per_length: bool,
    tol: float,
) -> None:
    """Thrust cut from a moving start (rotation rates in body lengths when ``per_length``):
    ½ νᵀ M ν plus W·BG·(1 − cos tilt) falls below a fifth and never grows."""
    descriptor, hydro = robot
    start = np.array(nu0)
    if per_length:
        start[3:] /= descriptor.length
    total = _energy(_run(descriptor, hydro, seconds=20.0, nu0=start))
    assert total[-1] < 0.2 * total[0]
    assert np.all(np.diff(total) <= tol * total[0])


def test_without_damping_mechanical_energy_is_conserved(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    """In an ideal fluid the Coriolis and restoring terms do no net work: energy is constant."""
    descriptor, hydro = robot
    scale = descriptor.length
    nu0 = np.array([1.0, 0.5, -0.5, 2.0 / scale, -1.0 / scale, 1.5 / scale]) * 0.2
    total = _energy(_run(descriptor, undamped(hydro), seconds=10.0, nu0=nu0))
    assert np.abs(total - total[0]).max() < 1e-6 * total[0]


def _fin_added_inertia(descriptor: RobotDescriptor, rho: float, axis: int) -> float:
    """Σ over fins of ∫ (ρ π c²/4) ((p × n)·e_axis)² dr along each blade at zero fin angle."""
    total = 0.0
    for fin in descriptor.fins:
        s, d0, root = (
            np.asarray(v) for v in (fin.shaft_axis, fin.reference_direction, fin.position)
        )
        n = -np.cross(s, d0)
        per_span = rho * math.pi * fin.chord**2 / 4.0

        def lever(r: float, root=root, d0=d0, n=n) -> float:
            return float(np.cross(root - r * d0, n)[axis] ** 2)

        total += per_span * quad(lever, 0.0, fin.length)[0]
    return total


@pytest.mark.parametrize("axis", [0, 1], ids=["roll", "pitch"])
def test_restoring_period(robot: tuple[RobotDescriptor, HydroParams], axis: int) -> None:
    """Small free roll (pitch) oscillation without damping: T = 2π √((I + A) / (W · BG))."""
    descriptor, hydro = robot
    ideal = undamped(hydro)
    added = _fin_added_inertia(descriptor, hydro.rho, axis)
    if axis == 1:
        _, _, k_rot = lamb_coefficients(descriptor.length, descriptor.hull_diameter)
        a, b = descriptor.length / 2, descriptor.hull_diameter / 2
        m_f = hydro.rho * 4 / 3 * math.pi * a * b * b
        added += k_rot * m_f * (a * a + b * b) / 5
    expected = (
        2 * math.pi * math.sqrt((hydro.inertia[axis] + added) / (descriptor.mass * G0 * hydro.bg))
    )
    start = (math.radians(3.0), 0.0) if axis == 0 else (0.0, math.radians(3.0))
    sim = _run(descriptor, ideal, seconds=8 * expected, euler0=start)
    angle = sim.motion.euler()[axis]
    assert zero_crossing_period(sim.motion.time, angle) == pytest.approx(expected, rel=0.02)


def test_halving_the_time_step_changes_a_30s_trajectory_little(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    """RK4 on a 30 s mixed program: 500 Hz vs 1 kHz differ by < 1 µm in position and < 1 µrad
    in attitude, and the difference shrinks by more than 8× per halving (fourth order)."""
    descriptor, hydro = robot
    program = make_program("mixed", descriptor, duration=30.0, seed=7)
    commands = program.commands(descriptor.sample_rate, descriptor.n_fins)
    runs = [
        simulate_motion(descriptor, hydro, commands, settings=SimSettings(rate=r)).motion
        for r in (500.0, 1000.0, 2000.0)
    ]
    d1 = np.abs(runs[0].pos - runs[1].pos).max()
    d2 = np.abs(runs[1].pos - runs[2].pos).max()
    dq = np.abs(runs[0].quat - runs[1].quat).max()
    assert np.abs(runs[0].pos[-1] - runs[0].pos[0]).max() > 0.5
    assert d1 < 1e-6
    assert 2 * dq < 1e-6
    assert d1 > 8 * d2
