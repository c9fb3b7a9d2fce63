"""The rules of dadyn.sim.derive: against the built-in robots' hand-set figures, against
independent computations, and on bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import tplquad

from dadyn.robot import G0, RobotDescriptor
from dadyn.sim.calibrate import steady_speed
from dadyn.sim.derive import (
    FIELD_ORDER,
    TOP_SPEED_BAND,
    TwinError,
    derive_hydro,
    skin_friction,
)
from dadyn.sim.params import HydroParams

from .helpers import ROBOTS, undamped, zero_crossing_period
from .test_physics import _run

KNOWN_MISSES = {
    ("microcat", "drag_coefficients", 1),
    ("microcat", "drag_coefficients", 2),
    ("microcat", "roll_drag", 0),
}
"""The figures derived more than 2× from the hand-set ones (docs/simulator.md: Micro-CAT's
hand-set sway/heave C_d 1.6 and roll drag are above what the bluff-body correlations give)."""


def _components(value: object) -> tuple[float, ...]:
    return value if isinstance(value, tuple) else (value,)  # type: ignore[return-value]


def _ratio(a: float, b: float) -> float:
    return 1.0 if a == b else max(a / b, b / a)


def test_derived_figures_against_the_hand_set_ones() -> None:
    """Every figure of both built-ins within 2× of the hand-set one, but the documented misses."""
    misses = set()
    for name, (descriptor, hand) in ROBOTS.items():
        derived = derive_hydro(descriptor).nominal()
        for field in FIELD_ORDER:
            pairs = zip(
                _components(getattr(derived, field)), _components(getattr(hand, field)), strict=True
            )
            for i, (d, h) in enumerate(pairs):
                if _ratio(d, h) > 2.0:
                    misses.add((name, field, i))
    assert misses == KNOWN_MISSES


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_derived_top_speed_within_30_percent(name: str) -> None:
    descriptor, hand = ROBOTS[name]
    fin = descriptor.fins[0]
    gait = {"amp": fin.amplitude_range[1], "freq": fin.frequency_range[1], "seconds": 40.0}
    u_hand = steady_speed(descriptor, hand, **gait)
    u_twin = steady_speed(descriptor, derive_hydro(descriptor).nominal(), **gait)
    assert abs(u_twin / u_hand - 1.0) < 0.30
    assert TOP_SPEED_BAND[0] < u_twin / descriptor.length < TOP_SPEED_BAND[1]


def test_nominal_inertia_is_the_uniform_cylinders() -> None:
    """Ixx and Iyy of the nominal rule against a numerical integral over a solid cylinder."""
    descriptor, _ = ROBOTS["ucat"]
    m, r, length = descriptor.mass, descriptor.hull_diameter / 2, descriptor.length
    density = m / (math.pi * r * r * length)

    def moment(axis: int) -> float:
        def integrand(z: float, y: float, x: float) -> float:
            p = (x, y, z)
            return density * sum(p[k] ** 2 for k in range(3) if k != axis)

        return tplquad(
            integrand,
            -length / 2,
            length / 2,
            -r,
            r,
            lambda x, y: -math.sqrt(max(r * r - y * y, 0.0)),
            lambda x, y: math.sqrt(max(r * r - y * y, 0.0)),
            epsabs=1e-9,
        )[0]

    fig = derive_hydro(descriptor).figures["inertia"]
    assert fig.nominal[0] == pytest.approx(moment(0), rel=1e-4)
    assert fig.nominal[1] == pytest.approx(moment(1), rel=1e-4)
    assert all(lo < nom < hi for lo, nom, hi in zip(fig.low, fig.nominal, fig.high, strict=True))


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_bg_from_a_stated_roll_period_gives_that_period(name: str) -> None:
    """The simulated undamped roll oscillation of the twin has the stated period (2 %)."""
    descriptor, _ = ROBOTS[name]
    period = 1.5
    hydro = derive_hydro(descriptor, {"roll_period": period}).nominal()
    sim = _run(descriptor, undamped(hydro), seconds=8 * period, euler0=(math.radians(3.0), 0.0))
    roll = sim.motion.euler()[0]
    assert zero_crossing_period(sim.motion.time, roll) == pytest.approx(period, rel=0.02)
    assert hydro.bg * descriptor.mass * G0 > 0


def test_skin_friction_laminar_and_turbulent() -> None:
    """Blasius below 5e5 and the ITTC-1957 line above, against textbook values."""
    assert skin_friction(1e4) == pytest.approx(0.01328, rel=1e-3)
    assert skin_friction(1e6) == pytest.approx(0.00469, rel=1e-2)


def test_stated_figures_are_fixed_and_draws_stay_in_their_ranges() -> None:
    descriptor, _ = ROBOTS["microcat"]
    derived = derive_hydro(descriptor, {"thrust_coefficient": 0.35, "inertia": [1e-3] * 3})
    assert derived.figures["thrust_coefficient"].source == "stated"
    assert not derived.figures["thrust_coefficient"].uncertain
    rng = np.random.default_rng(3)
    draws = [derived.draw(rng) for _ in range(50)]
    assert {d.thrust_coefficient for d in draws} == {0.35}
    assert {d.inertia for d in draws} == {(1e-3, 1e-3, 1e-3)}
    for field, fig in derived.figures.items():
        values = np.array([_components(getattr(d, field)) for d in draws])
        assert np.all(values >= np.array(fig.low) - 1e-12), field
        assert np.all(values <= np.array(fig.high) + 1e-12), field
        if fig.uncertain:
            assert np.ptp(values, axis=0).max() > 0, field
    again = derive_hydro(descriptor, {"thrust_coefficient": 0.35, "inertia": [1e-3] * 3})
    assert again.draw(np.random.default_rng(3)) == draws[0]
    assert isinstance(derived.nominal(), HydroParams)


def _descriptor(**update: object) -> RobotDescriptor:
    return ROBOTS["microcat"][0].model_copy(update=update)


@pytest.mark.parametrize(
    ("stated", "line"),
    [
        (
            {"drag_coefficients": [7.0, 1.0, 1.0]},
            "r.toml: hydrodynamics.drag_coefficients: 7.0 is outside its physical range [0.01, 3]",
        ),
        (
            {"bg": 0.2},
            "r.toml: hydrodynamics.bg: 0.2 is outside its physical range [1e-06, 0.05]",
        ),
        (
            {"fin_flexibilty": 0.5},
            "r.toml: hydrodynamics.fin_flexibilty: not a hydrodynamic figure (did you mean "
            "'fin_flexibility'?)",
        ),
        ({"servo_lag": "fast"}, "r.toml: hydrodynamics.servo_lag: 'fast' is not a number"),
        (
            {"bg": 0.01, "roll_period": 1.0},
            "r.toml: hydrodynamics.roll_period: give bg or roll_period, not both",
        ),
        (
            {"roll_period": 0.2},
            "r.toml: hydrodynamics.roll_period: 0.2 s needs bg = 0.231 m, more than the hull "
            "radius",
        ),
        (
            {"inertia": [1e-3, 1e-3]},
            "r.toml: hydrodynamics.inertia: give 3 number(s), got 2",
        ),
    ],
)
def test_bad_stated_figures_are_refused_naming_the_key(stated: dict, line: str) -> None:
    with pytest.raises(TwinError) as info:
        derive_hydro(ROBOTS["microcat"][0], stated, source="r.toml")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(line), message


def test_descriptors_the_rules_cannot_use_are_refused() -> None:
    with pytest.raises(TwinError, match=r"^r.toml: hull_diameter: 0.2 m exceeds the length"):
        derive_hydro(_descriptor(hull_diameter=0.2), source="r.toml")
    lateral = ROBOTS["microcat"][0].fins[0]
    with pytest.raises(TwinError, match=r"^r.toml: fins: 1 fin\(s\) with role 'lateral'"):
        derive_hydro(_descriptor(fins=(lateral,)), source="r.toml")
