"""Hydrodynamics from a descriptor: the rule set that gives every :class:`HydroParams` figure
a descriptor does not state, each with a plausible range (low, nominal, high).

The descriptor fixes mass, hull length L and diameter D, the fins (area S, span L_f, chord c,
frequency range) and the sensors; added mass, drag areas and the strip-theory yaw and pitch drag
already follow from it (:mod:`dadyn.sim.body`). The rules below derive the rest; a robot may
state any figure instead (``[hydrodynamics]`` in ``robot.toml``), which is then fixed (low =
nominal = high) and checked against its physical range. The reference speed of the Reynolds
numbers is one body length per second (the CAT robots' top speeds are 0.9–1.6 BL/s), so
``Re = L² / ν``. The rules, their sources and what they give the built-in robots are in
docs/simulator.md ("A twin from a descriptor").
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

from dadyn.errors import DadynError, Issue
from dadyn.robot import G0, RobotDescriptor
from dadyn.sim.body import fin_added_mass
from dadyn.sim.fins import fin_geometry
from dadyn.sim.params import HydroParams

NU_WATER = 1.0e-6
"""Kinematic viscosity of water at 20 °C [m²/s]."""
RHO_WATER = 1000.0
"""Fresh water [kg/m³]: the tanks the CAT robots swim in."""
REFERENCE_SPEED_BL = 1.0
"""Speed of the Reynolds numbers, in body lengths per second."""
LAMINAR_LIMIT = 5.0e5
"""Length Reynolds number below which the hull's boundary layer is taken as laminar."""
AXIAL_CYLINDER = ((0.5, 1.15), (1.0, 0.90), (2.0, 0.85), (4.0, 0.87), (7.0, 0.99))
"""Hoerner, *Fluid-Dynamic Drag* (1965), ch. 3: C_D of a flat-faced cylinder in axial flow
against L/D, on its frontal disc, at Re ≈ 1e5 (friction included)."""
AXIAL_REFERENCE_RE = 1.0e5
"""Reynolds number of :data:`AXIAL_CYLINDER`; the friction part is corrected from it."""
FINITE_CYLINDER = ((1.0, 0.63), (2.0, 0.68), (5.0, 0.74), (10.0, 0.82), (20.0, 0.90), (40.0, 0.98))
"""Wieselsberger's ratio κ of a finite cylinder's cross-flow C_D to the infinite one's, against
L/D (Hoerner 1965, ch. 3; White, *Fluid Mechanics*, table 7.3)."""
FLAT_PLATE_NORMAL = ((1.0, 1.18), (5.0, 1.20), (10.0, 1.30), (20.0, 1.50))
"""C_D of a rectangular plate normal to the flow against its aspect ratio (Hoerner 1965,
ch. 3; White, *Fluid Mechanics*, table 7.3); 1.98 for the infinite plate."""
BG_FRACTION = (0.04, 0.08, 0.16)
"""Metacentric height BG as a fraction of the hull diameter without a stated roll period [E]."""
DAMPING_TIMES = (30.0, 15.0, 15.0, 7.5, 7.5, 7.5)
"""Linear damping times per DOF in Froude units √(L/g) [E]: no textbook rule exists for a
fin-driven body's linear damping; these are the CAT family's own figures made dimensionless."""
SERVO_PHASE = (0.25, 0.5, 0.9)
"""Servo phase lag 2π f_max τ at the top fin frequency [rad] [E]: a servo sized for its fin
follows the fastest gait with about 10 % amplitude loss."""
TOP_SPEED_BAND = (0.2, 3.0)
"""Plausible top speed of a fin-driven robot [body lengths per second]."""
SIZES = {"inertia": 3, "drag_coefficients": 3, "linear_damping_time": 6, "pressure_port": 3}
"""Number of components of the figures that are not single numbers."""
EXTRA_KEYS = ("roll_period",)
"""Keys of ``[hydrodynamics]`` that are not :class:`HydroParams` fields."""

Source = Literal["stated", "derived"]
Values = tuple[float, ...]


class Figure(BaseModel):
    """One figure's range: ``low ≤ nominal ≤ high`` per component, and where it came from."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    low: Values
    nominal: Values
    high: Values
    source: Source
    rule: str

    @property
    def uncertain(self) -> bool:
        """Whether the figure has a range to draw from."""
        return any(h > lo for lo, h in zip(self.low, self.high, strict=True))


class TwinError(DadynError):
    """A descriptor the rules cannot derive a twin from, a stated figure out of its physical
    range, or a twin whose simulated top speed leaves the plausible band."""


def _fixed(value: Values, rule: str, source: Source = "derived") -> Figure:
    return Figure(low=value, nominal=value, high=value, source=source, rule=rule)


def _scaled(nominal: Values, low: float, high: float, rule: str) -> Figure:
    return Figure(
        low=tuple(v * low for v in nominal),
        nominal=nominal,
        high=tuple(v * high for v in nominal),
        source="derived",
        rule=rule,
    )


def skin_friction(reynolds: float) -> float:
    """Flat-plate skin-friction coefficient: Blasius' laminar ``1.328 / √Re`` below
    :data:`LAMINAR_LIMIT`, the ITTC-1957 line ``0.075 / (log₁₀ Re − 2)²`` above."""
    if reynolds < LAMINAR_LIMIT:
        return 1.328 / math.sqrt(reynolds)
    return 0.075 / (math.log10(reynolds) - 2.0) ** 2


def _interp(table: tuple[tuple[float, float], ...], x: float) -> float:
    xs, ys = zip(*table, strict=True)
    return float(np.interp(x, xs, ys))


def cylinder_cross_flow(reynolds_d: float) -> float:
    """C_D of an infinite circular cylinder across the flow, ``1 + 10 Re_D^(-2/3)`` (White,
    *Viscous Fluid Flow*: the curve fit for 1 < Re_D < 2·10⁵; held at its 2·10⁵ value above)."""
    return 1.0 + 10.0 * min(reynolds_d, 2.0e5) ** (-2.0 / 3.0)


def reynolds_number(descriptor: RobotDescriptor) -> float:
    """The hull's length Reynolds number at :data:`REFERENCE_SPEED_BL`."""
    return REFERENCE_SPEED_BL * descriptor.length**2 / NU_WATER


def _inertia(d: RobotDescriptor) -> Figure:
    """Rigid-body inertia about the CG from mass and hull (the fins' own mass is unknown)."""
    m, r, length = d.mass, d.hull_diameter / 2.0, d.length
    spheroid = (0.4 * m * r**2,) + (m * (length**2 / 4.0 + r**2) / 5.0,) * 2
    cylinder = (0.5 * m * r**2,) + (m * (3.0 * r**2 + length**2) / 12.0,) * 2
    shell = (m * r**2,) + (m * (r**2 / 2.0 + length**2 / 12.0),) * 2
    return Figure(
        low=spheroid,
        nominal=cylinder,
        high=shell,
        source="derived",
        rule="mass spread evenly over the hull's cylinder (low: a solid spheroid, high: a "
        "thin-walled tube)",
    )


def _bg(d: RobotDescriptor, inertia_x: float, rho: float, roll_period: float | None) -> Figure:
    """Metacentric height: the roll-period formula inverted, or a fraction of the diameter."""
    if roll_period is None:
        lo, nom, hi = (f * d.hull_diameter for f in BG_FRACTION)
        rule = f"{BG_FRACTION[1]:g} × hull diameter ({BG_FRACTION[0]:g}–{BG_FRACTION[2]:g})"
        return Figure(low=(lo,), nominal=(nom,), high=(hi,), source="derived", rule=rule)
    a44 = float(fin_added_mass(fin_geometry(d), rho)[3, 3])
    bg = 4.0 * math.pi**2 * (inertia_x + a44) / (d.mass * G0 * roll_period**2)
    return _fixed((bg,), f"from the stated roll period {roll_period:g} s: 4π²(Ixx + A44)/(W T²)")


def _drag(d: RobotDescriptor) -> Figure:
    """Quadratic drag coefficients of the bare hull in surge, sway and heave (Hoerner, White)."""
    slender = d.length / d.hull_diameter
    re = reynolds_number(d)
    wetted = 4.0 * slender
    surge = _interp(AXIAL_CYLINDER, slender) + wetted * (
        skin_friction(re) - skin_friction(AXIAL_REFERENCE_RE)
    )
    re_d = re * d.hull_diameter / d.length
    cross = _interp(FINITE_CYLINDER, slender) * cylinder_cross_flow(re_d)
    return _scaled(
        (surge, cross, cross),
        0.7,
        2.0,
        "surge: Hoerner's axial blunt cylinder at L/D, friction corrected to Re; sway, heave: "
        "Wieselsberger's finite cylinder × White's cross-flow C_D(Re_D); range × 0.7–2 "
        "(appendages)",
    )


def _roll_drag(d: RobotDescriptor, rho: float, cross: float) -> Figure:
    """Quadratic roll damping of the hull: strip theory with the sway coefficient ``cross``."""
    length, diameter = d.length, d.hull_diameter
    friction = 0.5 * rho * skin_friction(reynolds_number(d)) * math.pi * diameter * length
    friction *= (diameter / 2.0) ** 3
    strip = rho * length * diameter**4 / 64.0
    return Figure(
        low=(friction,),
        nominal=(strip * cross,),
        high=(strip * max(1.98, cross),),
        source="derived",
        rule="strip theory of the hull section as a plate of span D, ρ C_y L D⁴/64 (low: skin "
        "friction of a circular section, high: the 2-D plate's C_D 1.98)",
    )


def _damping(d: RobotDescriptor) -> Figure:
    """Linear damping times: Froude-scaled CAT-family figures (no textbook rule exists)."""
    unit = math.sqrt(d.length / G0)
    return _scaled(
        tuple(t * unit for t in DAMPING_TIMES),
        0.5,
        2.0,
        "Froude times × √(L/g): 30 surge, 15 sway and heave, 7.5 rotations (× 0.5–2)",
    )


def _normal_force(d: RobotDescriptor) -> Figure:
    """Blade-element normal-force coefficient of the fins from their aspect ratio."""
    ratios = [f.length / f.chord for f in d.fins if f.chord is not None]
    c_n = _interp(FLAT_PLATE_NORMAL, float(np.mean(ratios)))
    rule = "Hoerner's flat plate normal to the flow at the fins' span/chord (× 0.85–1.15)"
    return _scaled((c_n,), 0.85, 1.15, rule)


def _servo(d: RobotDescriptor) -> Figure:
    """Servo lag: a servo sized to follow the top fin frequency with a set phase lag."""
    f_max = max(f.frequency_range[1] for f in d.fins)
    lo, nom, hi = (phase / (2.0 * math.pi * f_max) for phase in SERVO_PHASE)
    return Figure(
        low=(lo,),
        nominal=(nom,),
        high=(hi,),
        source="derived",
        rule=f"phase lag {SERVO_PHASE[1]:g} rad at the top fin frequency {f_max:g} Hz "
        f"({SERVO_PHASE[0]:g}–{SERVO_PHASE[2]:g})",
    )


def _constants(d: RobotDescriptor) -> dict[str, Figure]:
    """The figures with no geometric rule: CAT-family values with their ranges."""

    def ranged(lo: float, nom: float, hi: float, rule: str) -> Figure:
        return Figure(low=(lo,), nominal=(nom,), high=(hi,), source="derived", rule=rule)

    port = (0.2 * d.length, 0.0, 0.45 * d.hull_diameter)
    return {
        "buoyancy_ratio": _fixed((1.0,), "trimmed neutral"),
        "thrust_coefficient": ranged(
            0.25, 0.4, 0.6, "C_T of the thrust law; fin size enters through S and L_f"
        ),
        "advance_ratio_zero": ranged(2.0, 3.0, 4.0, "J₀ of oscillating fins, 2–4"),
        "fin_flexibility": ranged(0.2, 0.3, 0.5, "silicone fins, low end of 0.3–1"),
        "pressure_port": _fixed(port, "top of the hull, 0.2 L forward of the centre"),
        "pressure_coefficient": ranged(0.0, 0.3, 0.6, "port partly facing the flow"),
    }


def physical_ranges(d: RobotDescriptor) -> dict[str, tuple[float, float]]:
    """The physical range of each stated figure (a value outside it is refused)."""
    reach = math.hypot(d.length / 2.0, d.hull_diameter / 2.0) + max(f.length for f in d.fins)
    half_l, half_d = d.length / 2.0, d.hull_diameter / 2.0
    return {
        "rho": (990.0, 1050.0),
        "buoyancy_ratio": (0.9, 1.1),
        "bg": (1e-6, half_d),
        "inertia": (1e-12, d.mass * reach**2),
        "drag_coefficients": (0.01, 3.0),
        "roll_drag": (0.0, RHO_WATER * 3.0 * d.length * (2 * reach) ** 4 / 64.0),
        "linear_damping_time": (0.01, 1e4),
        "thrust_coefficient": (0.0, 2.0),
        "advance_ratio_zero": (0.5, 10.0),
        "normal_force_coefficient": (0.0, 2.0),
        "fin_flexibility": (0.0, 1.0),
        "servo_lag": (1e-4, 0.5),
        "pressure_port": (-max(half_l, half_d), max(half_l, half_d)),
        "pressure_coefficient": (-1.0, 1.0),
        "roll_period": (0.05, 60.0),
    }


FIELD_ORDER = tuple(HydroParams.model_fields)


class DerivedHydro(BaseModel):
    """Every :class:`HydroParams` figure of a twin with its range (:func:`derive_hydro`)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    robot: str
    reynolds: float
    figures: dict[str, Figure]

    def _params(self, values: Mapping[str, Values]) -> HydroParams:
        data = {k: (v if len(v) > 1 else v[0]) for k, v in values.items()}
        return HydroParams.model_validate(data)

    def nominal(self) -> HydroParams:
        """The twin's figures at their nominal values."""
        return self._params({k: f.nominal for k, f in self.figures.items()})

    def draw(self, rng: np.random.Generator) -> HydroParams:
        """One draw of the uncertain figures, each component log-uniform on its range (uniform
        where the range touches zero); stated figures stay as stated."""
        values: dict[str, Values] = {}
        for name in FIELD_ORDER:
            fig = self.figures[name]
            out = []
            for lo, nom, hi in zip(fig.low, fig.nominal, fig.high, strict=True):
                if hi <= lo:
                    out.append(nom)
                elif lo > 0:
                    out.append(float(math.exp(rng.uniform(math.log(lo), math.log(hi)))))
                else:
                    out.append(float(rng.uniform(lo, hi)))
            values[name] = tuple(out)
        return self._params(values)

    def ranges(self) -> dict[str, dict[str, Any]]:
        """The figures' ranges as JSON-ready data (written into a twin dataset's manifest)."""
        return {
            k: {
                "low": list(f.low),
                "nominal": list(f.nominal),
                "high": list(f.high),
                "source": f.source,
                "rule": f.rule,
            }
            for k, f in self.figures.items()
        }


def _check_descriptor(d: RobotDescriptor, source: str) -> None:
    issues = []
    if d.hull_diameter > d.length:
        issues.append(
            Issue(
                source,
                "hull_diameter",
                f"{d.hull_diameter:g} m exceeds the length "
                f"{d.length:g} m; the rules model the hull as a prolate body (L ≥ D)",
            )
        )
    lateral = [f for f in d.fins if f.role == "lateral"]
    if len(lateral) != 2:
        issues.append(
            Issue(
                source,
                "fins",
                f"{len(lateral)} fin(s) with role 'lateral'; the twin's "
                "scenarios and depth hold need two lateral fins (a left and a right)",
            )
        )
    if issues:
        raise TwinError(issues)


def _stated(
    d: RobotDescriptor, stated: Mapping[str, Any], source: str
) -> tuple[dict[str, Values], float | None]:
    """The stated figures as tuples, each checked against its physical range."""
    known = (*FIELD_ORDER, *EXTRA_KEYS)
    limits = physical_ranges(d)
    issues, out = [], {}
    for key, value in stated.items():
        where = f"hydrodynamics.{key}"
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            issues.append(
                Issue(source, where, f"not a hydrodynamic figure{hint}; known: {', '.join(known)}")
            )
            continue
        values = value if isinstance(value, list | tuple) else [value]
        if any(isinstance(v, bool) or not isinstance(v, int | float) for v in values):
            issues.append(Issue(source, where, f"{value!r} is not a number (or a list of them)"))
            continue
        size = SIZES.get(key, 1)
        if len(values) != size:
            issues.append(Issue(source, where, f"give {size} number(s), got {len(values)}"))
            continue
        lo, hi = limits[key]
        bad = [v for v in values if not (math.isfinite(v) and lo <= v <= hi)]
        if bad:
            issues.append(
                Issue(
                    source, where, f"{bad[0]!r} is outside its physical range [{lo:.3g}, {hi:.3g}]"
                )
            )
            continue
        out[key] = tuple(float(v) for v in values)
    if issues:
        raise TwinError(issues)
    roll_period = out.pop("roll_period", (None,))[0]
    if roll_period is not None and "bg" in out:
        raise TwinError(
            Issue(
                source,
                "hydrodynamics.roll_period",
                "give bg or roll_period, not both (the roll period sets bg)",
            )
        )
    return out, roll_period


def derive_hydro(
    descriptor: RobotDescriptor,
    stated: Mapping[str, Any] | None = None,
    *,
    source: str = "robot.toml",
) -> DerivedHydro:
    """Every :class:`HydroParams` figure of ``descriptor``: stated where ``stated`` gives it
    (fixed), else by the module's rules with a plausible range.

    Parameters
    ----------
    descriptor
        The robot's body, fins and sensors.
    stated
        The ``[hydrodynamics]`` table: :class:`HydroParams` fields and ``roll_period`` [s].
    source
        The file the table came from, named in errors.

    Raises
    ------
    TwinError
        The hull is wider than long, the fins lack two lateral ones, or a stated figure is
        unknown, not a number, or outside its physical range; one line per problem naming
        ``hydrodynamics.<key>``.
    """
    _check_descriptor(descriptor, source)
    given, roll_period = _stated(descriptor, dict(stated or {}), source)
    rho = given.get("rho", (RHO_WATER,))[0]
    figures: dict[str, Figure] = {"rho": _fixed((rho,), "fresh water")}
    stated_figures = {k: _fixed(v, "stated", "stated") for k, v in given.items()}
    figures["inertia"] = stated_figures.get("inertia", _inertia(descriptor))
    figures["bg"] = _bg(descriptor, figures["inertia"].nominal[0], rho, roll_period)
    if roll_period is not None and not figures["bg"].nominal[0] <= descriptor.hull_diameter / 2:
        raise TwinError(
            Issue(
                source,
                "hydrodynamics.roll_period",
                f"{roll_period:g} s needs "
                f"bg = {figures['bg'].nominal[0]:.3g} m, more than the hull radius",
            )
        )
    figures["drag_coefficients"] = _drag(descriptor)
    cross = given.get("drag_coefficients", figures["drag_coefficients"].nominal)[1]
    figures["roll_drag"] = _roll_drag(descriptor, rho, cross)
    figures["linear_damping_time"] = _damping(descriptor)
    figures["normal_force_coefficient"] = _normal_force(descriptor)
    figures["servo_lag"] = _servo(descriptor)
    figures.update(_constants(descriptor))
    figures.update(stated_figures)
    figures = {k: figures[k] for k in FIELD_ORDER}
    derived = DerivedHydro(
        robot=descriptor.name, reynolds=reynolds_number(descriptor), figures=figures
    )
    try:
        derived.nominal()
    except ValidationError as exc:
        first = exc.errors()[0]
        key = ".".join(str(p) for p in first["loc"][:1])
        raise TwinError(Issue(source, f"hydrodynamics.{key}", first["msg"])) from None
    return derived
