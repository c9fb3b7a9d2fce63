"""Scaled robot families: the same design at geometric scale ``s``, and the rule that sets
every figure of the copy.

A scaled copy is geometrically similar to its original (every length × s) and runs at *Froude*
similarity: gravity acts on the copy's roll and pitch (weight × BG) as on the original, so
times go as ``s^½``, speeds as ``s^½``, frequencies and rates as ``s^-½``. With every
dimensionless figure of the simulator kept (C_T, J₀, C_N, flexibility, amplitude and offset
ranges), the copy's equations of motion in dimensionless form are the original's, with one
stated exception: the copy swims at another Reynolds number, ``Re ∝ U L ∝ s^(3/2)``, and its
resistance coefficients follow ``Re^(-n)``, n = :data:`REYNOLDS_EXPONENT`. The electronics
(IMU, pressure sensor, camera, sample rate) are the same hardware. The derivation of what that
does to the dimensionless labels, and the test of it, are in docs/simulator.md ("Scaled robot
families").

Descriptor (:func:`scaled_descriptor`):

=====================  ==========  ========================================================
field                  power of s  why
=====================  ==========  ========================================================
``name``               –           ``<name>@<s>`` (``ucat@0.5``): a distinct robot
``mass``               3           same density (neutral buoyancy is kept by the ratio)
``length``, diameter   1           geometric similarity
fin ``position``       1           geometric similarity
fin axes, directions   0           angles are kept
fin ``area``           2           geometric similarity
fin ``length``         1           geometric similarity
fin ``chord``          1           geometric similarity
amplitude, offset      0           angles are kept (the same gaits)
fin frequency range    −½          Froude: f·√(L/g) kept, see below
sensors                0           same hardware: noise densities, biases, rates, camera
``sample_rate``        0           same electronics (and the simulator's rates must divide
                                   its 500 Hz step)
=====================  ==========  ========================================================

Frequencies follow Froude (f ∝ s^-½) rather than "same servos" (f kept): the roll and pitch
periods 2π√((I + A)/(W·BG)) go as s^½, so only f ∝ s^-½ keeps the fins beating at the same
fraction of them and keeps the restoring moment's share of the fluid moments; a servo sized for
the copy's lighter fins is also faster (Micro-CAT's servos run to 3 Hz, U-CAT's to 2.3 Hz).

Hydrodynamics (:func:`scaled_hydro`), with the resistance factor ``k = s^(-3n/2)``:

=========================  ============  ==================================================
field                      power of s    why
=========================  ============  ==================================================
``rho``                    0             same water
``buoyancy_ratio``         0             same trim
``bg``                     1             a length
``inertia``                5             mass × length²
``drag_coefficients``      × k           C_d ∝ Re^-n
``roll_drag``              5, × k        ρ C L⁵, its coefficient C ∝ Re^-n
``linear_damping_time``    ½, / k        a Froude time; the linear-damping *rate* ∝ Re^-n
``thrust_coefficient``,    0             dimensionless
``advance_ratio_zero``,
``normal_force_coeff.``,
``fin_flexibility``
``servo_lag``              ½             a Froude time: 2π f τ kept (the same amplitude loss)
``pressure_port``          1             a position
``pressure_coefficient``   0             dimensionless
=========================  ============  ==================================================

n = 1/4 is what the CAT family's own two robots imply: applied to U-CAT at Micro-CAT's length
ratio (s = 0.3) it gives C_d (1.41, 1.73, 1.73) and damping times (2.8, 1.4, 1.4, 0.70, 0.70,
0.70) s, against Micro-CAT's separately estimated (1.4, 1.6, 1.6) and (3, 1.5, 1.5, 0.8,
0.8, 0.8) s.
"""

from __future__ import annotations

import math
from dataclasses import replace

from dadyn.errors import DadynError
from dadyn.robot import FinSpec, RobotDescriptor
from dadyn.sim.params import HydroParams
from dadyn.sim.scenarios import Program

SCALE_SEPARATOR = "@"
"""Between a robot's name and its scale in a scaled copy's name (``ucat@0.5``)."""
MAX_SCALE = 3.0
"""Largest scale: beyond a 2 m hull the simulator's tank-scale figures (1 m camera range,
1 m depth hold, shared electronics) stop describing a plausible robot."""
MIN_SAMPLES_PER_CYCLE = 8.0
"""A copy's top fin frequency must leave this many samples per cycle at its sample rate, so
that the recordings still resolve the fin frequency and its 2f, 3f harmonics."""
REYNOLDS_EXPONENT = 0.25
"""n of the resistance law C ∝ Re^-n (C_d, roll drag, linear-damping rate)."""
FROUDE = 0.5
"""Power of s of a Froude time (times and speeds ∝ s^½)."""


def check_scale(s: float) -> None:
    """Refuse a scale that is not a finite number in (0, :data:`MAX_SCALE`]."""
    if not (math.isfinite(s) and 0.0 < s <= MAX_SCALE):
        raise DadynError(f"scale must be a number in (0, {MAX_SCALE:g}], got {s!r}")


def scaled_name(name: str, s: float) -> str:
    """``<name>@<s>`` (``ucat@0.5``, ``ucat@1.5``): legal in file names, labels and TOML."""
    return f"{name}{SCALE_SEPARATOR}{s:g}"


def resistance_factor(s: float, reynolds_exponent: float = REYNOLDS_EXPONENT) -> float:
    """``k = (Re_s / Re_1)^-n = s^(-3n/2)``: how much larger every resistance coefficient of
    the copy is (Re ∝ U L ∝ s^(3/2) at Froude similarity)."""
    return s ** (-1.5 * reynolds_exponent)


def _scaled_fin(fin: FinSpec, s: float) -> FinSpec:
    f_lo, f_hi = fin.frequency_range
    chord = fin.chord if fin.chord is not None else fin.area / fin.length
    return FinSpec.model_validate(
        {
            **fin.model_dump(),
            "position": tuple(c * s for c in fin.position),
            "area": fin.area * s**2,
            "length": fin.length * s,
            "chord": chord * s,
            "frequency_range": (f_lo * s**-FROUDE, f_hi * s**-FROUDE),
        }
    )


def scaled_descriptor(descriptor: RobotDescriptor, s: float) -> RobotDescriptor:
    """The descriptor of ``descriptor``'s design at scale ``s`` (the rule of the module).

    ``s == 1`` returns ``descriptor`` itself, so the unscaled robot keeps its name, cache key
    and recordings.

    Raises
    ------
    ValueError
        ``s`` is outside (0, :data:`MAX_SCALE`], or so small that the copy's top fin frequency
        leaves fewer than :data:`MIN_SAMPLES_PER_CYCLE` samples per cycle.
    """
    check_scale(s)
    if s == 1.0:
        return descriptor
    top = max(f.frequency_range[1] for f in descriptor.fins) * s**-FROUDE
    limit = descriptor.sample_rate / MIN_SAMPLES_PER_CYCLE
    if top > limit:
        smallest = (max(f.frequency_range[1] for f in descriptor.fins) / limit) ** 2
        raise DadynError(
            f"robot {descriptor.name!r}: scale {s:g} makes its fins beat at up to {top:.3g} Hz, "
            f"more than 1/{MIN_SAMPLES_PER_CYCLE:g} of its {descriptor.sample_rate:g} Hz sample "
            f"rate; use a scale of at least {math.ceil(smallest * 1000) / 1000:g}"
        )
    return RobotDescriptor(
        name=scaled_name(descriptor.name, s),
        description=f"{descriptor.description} (scaled copy, s = {s:g})".lstrip(),
        mass=descriptor.mass * s**3,
        length=descriptor.length * s,
        hull_diameter=descriptor.hull_diameter * s,
        fins=tuple(_scaled_fin(f, s) for f in descriptor.fins),
        sensors=descriptor.sensors,
        sample_rate=descriptor.sample_rate,
    )


def scaled_hydro(
    hydro: HydroParams, s: float, *, reynolds_exponent: float = REYNOLDS_EXPONENT
) -> HydroParams:
    """The hydrodynamic parameters of a robot's design at scale ``s`` (the rule of the module).

    ``reynolds_exponent`` is n of C ∝ Re^-n; 0 gives the exactly similar copy (constant
    coefficients), which the physics tests compare against. ``s == 1`` returns ``hydro``.

    Raises
    ------
    ValueError
        ``s`` is outside (0, :data:`MAX_SCALE`].
    """
    check_scale(s)
    if s == 1.0:
        return hydro
    k = resistance_factor(s, reynolds_exponent)
    return HydroParams.model_validate(
        {
            **hydro.model_dump(),
            "bg": hydro.bg * s,
            "inertia": tuple(i * s**5 for i in hydro.inertia),
            "drag_coefficients": tuple(c * k for c in hydro.drag_coefficients),
            "roll_drag": hydro.roll_drag * s**5 * k,
            "linear_damping_time": tuple(t * s**FROUDE / k for t in hydro.linear_damping_time),
            "servo_lag": hydro.servo_lag * s**FROUDE,
            "pressure_port": tuple(c * s for c in hydro.pressure_port),
        }
    )


def scaled_program(program: Program, s: float) -> Program:
    """A program's Froude image for the copy at scale ``s``: segment durations and ramps
    × s^½, frequencies × s^-½, amplitudes and offsets kept, so the copy swims the same
    dimensionless commands (what :func:`dadyn.sim.scenarios.make_program` draws for the
    scaled descriptor, stretched in time)."""
    check_scale(s)
    t, f = s**FROUDE, s**-FROUDE
    return replace(
        program,
        segments=tuple(
            replace(g, duration=g.duration * t, ramp=g.ramp * t, freq=g.freq * f)
            for g in program.segments
        ),
    )
