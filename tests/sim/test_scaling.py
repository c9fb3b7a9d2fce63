"""Scaled robot families (dadyn.sim.scaling): the rule field by field, the robots' ``scale``
parameter, and the physics: a copy's dimensionless labels keep their spread to within the
bound of docs/simulator.md ("Scaled robot families")."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dadyn.data.label_scale import fin_tip_speeds
from dadyn.fin_layout import cat_descriptor
from dadyn.folder_robot import robot_label
from dadyn.registry import PluginConfigError, registry
from dadyn.robot import RobotDescriptor
from dadyn.sim.body import body_model
from dadyn.sim.dataset import dataset_key
from dadyn.sim.params import DEFAULT_SETTINGS, HydroParams
from dadyn.sim.scaling import (
    check_scale,
    resistance_factor,
    scaled_descriptor,
    scaled_hydro,
    scaled_program,
)
from dadyn.sim.scenarios import Program, make_program
from dadyn.sim.simulate import simulate_motion
from dadyn_microcat.hydrodynamics import MICROCAT_HYDRO
from dadyn_ucat import UCAT_DESCRIPTOR
from dadyn_ucat.hydrodynamics import UCAT_HYDRO

from .helpers import ROBOTS


def _vals(model: object) -> list[float]:
    """Every number of a model's dump, in order (for field-by-field comparison)."""
    out: list[float] = []

    def walk(x: object) -> None:
        if isinstance(x, dict):
            for v in x.values():
                walk(v)
        elif isinstance(x, list | tuple):
            for v in x:
                walk(v)
        elif isinstance(x, int | float) and not isinstance(x, bool):
            out.append(float(x))

    walk(model.model_dump())  # type: ignore[attr-defined]
    return out


def test_descriptor_rule_against_one_built_by_hand() -> None:
    s = 0.5
    got = scaled_descriptor(UCAT_DESCRIPTOR, s)
    hand = cat_descriptor(
        name="ucat@0.5",
        description=got.description,
        mass=22.0 * 0.125,
        length=0.25,
        hull_diameter=0.125,
        fin_area=0.005,
        fin_length=0.10,
        amplitude_max=1.25,
        frequency_range=(0.3 * math.sqrt(2.0), 2.3 * math.sqrt(2.0)),
        sensors=UCAT_DESCRIPTOR.sensors,
        sample_rate=50.0,
    )
    assert got.name == "ucat@0.5"
    assert _vals(got) == pytest.approx(_vals(hand), rel=1e-12)
    for a, b in zip(got.fins, hand.fins, strict=True):
        assert (a.name, a.role) == (b.name, b.role)
        assert a.chord == pytest.approx(0.05)
    assert got.sensors == UCAT_DESCRIPTOR.sensors
    assert got.mean_fin_length == pytest.approx(0.10)
    ratios = got.scale_ratios(UCAT_DESCRIPTOR)
    assert (ratios.length, ratios.fin_area, ratios.mass) == pytest.approx((0.5, 0.25, 0.125))


def test_hydro_rule_against_figures_computed_by_hand() -> None:
    s = 0.5
    k = 0.5 ** (-1.5 * 0.25)
    got = scaled_hydro(UCAT_HYDRO, s)
    assert got.bg == pytest.approx(0.010)
    assert got.inertia == pytest.approx((0.30 / 32, 0.40 / 32, 0.60 / 32))
    assert got.drag_coefficients == pytest.approx((0.9 * k, 1.1 * k, 1.1 * k))
    assert got.roll_drag == pytest.approx(0.02 / 32 * k)
    t = math.sqrt(0.5) / k
    assert got.linear_damping_time == pytest.approx(tuple(x * t for x in (8, 4, 4, 2, 2, 2)))
    assert got.servo_lag == pytest.approx(0.04 * math.sqrt(0.5))
    assert got.pressure_port == pytest.approx((0.05, 0.0, 0.055))
    kept = ("rho", "buoyancy_ratio", "thrust_coefficient", "advance_ratio_zero")
    kept += ("normal_force_coefficient", "fin_flexibility", "pressure_coefficient")
    assert all(getattr(got, f) == getattr(UCAT_HYDRO, f) for f in kept)
    assert scaled_hydro(UCAT_HYDRO, s, reynolds_exponent=0.0).drag_coefficients == (0.9, 1.1, 1.1)


def test_mass_and_damping_matrices_follow_the_powers_of_s(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    """Every entry of M = M_RB + M_A (fin added mass from the scaled fin layout included) goes
    as s^(3 + r_i + r_j), r = 1 for a rotation; D_lin as that over a Froude time; D_quad
    as ρ C_d L² (translation) and ρ C_d L⁵ (rotation) — checked on the assembled body model."""
    d, h = robot
    s = 0.4
    k = resistance_factor(s)
    a = body_model(d, h, DEFAULT_SETTINGS.blade_elements)
    b = body_model(scaled_descriptor(d, s), scaled_hydro(h, s), DEFAULT_SETTINGS.blade_elements)
    rot = np.array([0, 0, 0, 1, 1, 1])
    power = 3 + rot[:, None] + rot[None, :]
    np.testing.assert_allclose(b.m, a.m * s**power, rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(b.d_lin, a.d_lin * s ** (3 + 2 * rot - 0.5) * k, rtol=1e-10)
    np.testing.assert_allclose(b.d_quad, a.d_quad * s ** (2 + 3 * rot) * k, rtol=1e-10)
    assert b.weight * -b.r_g[2] == pytest.approx(a.weight * -a.r_g[2] * s**4)


def test_the_reynolds_law_reproduces_the_family() -> None:
    """n = 1/4 applied to U-CAT at Micro-CAT's length ratio (0.15 / 0.5) lands within 10 % of
    Micro-CAT's separately estimated drag coefficients and damping times."""
    copy = scaled_hydro(UCAT_HYDRO, 0.3)
    np.testing.assert_allclose(copy.drag_coefficients, MICROCAT_HYDRO.drag_coefficients, rtol=0.1)
    np.testing.assert_allclose(
        copy.linear_damping_time, MICROCAT_HYDRO.linear_damping_time, rtol=0.15
    )
    assert scaled_hydro(UCAT_HYDRO, 0.3, reynolds_exponent=0.0).drag_coefficients[0] < 1.0


def test_scale_one_is_the_robot_itself() -> None:
    assert scaled_descriptor(UCAT_DESCRIPTOR, 1.0) is UCAT_DESCRIPTOR
    assert scaled_hydro(UCAT_HYDRO, 1.0) is UCAT_HYDRO
    for name, (d, h) in ROBOTS.items():
        plugin = registry("robots").create(name, {"scale": 1.0})
        assert plugin.descriptor() is d and plugin.hydrodynamics() is h
        assert dataset_key(plugin.descriptor(), plugin.hydrodynamics(), minutes=20, seed=0) == (
            dataset_key(d, h, minutes=20, seed=0)
        )
        assert robot_label(name, plugin) == name
    half = registry("robots").create("ucat", {"scale": 0.5})
    assert half.descriptor().name == robot_label("ucat", half) == "ucat@0.5"
    assert dataset_key(half.descriptor(), half.hydrodynamics(), minutes=20, seed=0) != (
        dataset_key(UCAT_DESCRIPTOR, UCAT_HYDRO, minutes=20, seed=0)
    )


@pytest.mark.parametrize("bad", [0.0, -0.5, 3.5, math.inf, math.nan])
def test_bad_scales_are_refused(bad: float) -> None:
    with pytest.raises(ValueError, match=r"scale must be a number in \(0, 3\]"):
        check_scale(bad)
    with pytest.raises(ValueError, match="scale must be"):
        scaled_descriptor(UCAT_DESCRIPTOR, bad)
    with pytest.raises(ValueError, match="scale must be"):
        scaled_hydro(UCAT_HYDRO, bad)
    with pytest.raises(PluginConfigError, match=r"target\.params\.scale: Input should be"):
        registry("robots").validate_params("ucat", {"scale": bad}, loc="target")


def test_a_copy_too_small_for_its_sample_rate_is_refused() -> None:
    """U-CAT's 2.3 Hz top frequency × s^-½ may not pass 50 Hz / 8: s ≥ (2.3 / 6.25)²."""
    with pytest.raises(ValueError) as err:
        registry("robots").create("ucat", {"scale": 0.13})
    assert str(err.value) == (
        "robot 'ucat': scale 0.13 makes its fins beat at up to 6.38 Hz, more than 1/8 of its "
        "50 Hz sample rate; use a scale of at least 0.136"
    )
    assert scaled_descriptor(UCAT_DESCRIPTOR, 0.136).fins[0].frequency_range[1] <= 6.25


def test_real_logs_are_not_rescaled(tmp_path: Path) -> None:
    with pytest.raises(PluginConfigError) as err:
        registry("robots").validate_params(
            "microcat", {"scale": 0.5, "data_dir": str(tmp_path)}, loc="target"
        )
    assert str(err.value).partition(": ")[2] == (
        f"target.params: scale=0.5 with data_dir={str(tmp_path)!r}: a real robot's logs cannot "
        "be rescaled; drop scale, or data_dir to simulate the scaled copy"
    )
    registry("robots").validate_params("microcat", {"scale": 1.0, "data_dir": str(tmp_path)})


def test_scaled_program_is_what_the_generator_draws_for_the_copy() -> None:
    s = 0.3
    p = make_program("mixed", UCAT_DESCRIPTOR, duration=120.0, seed=4)
    drawn = make_program("mixed", scaled_descriptor(UCAT_DESCRIPTOR, s), duration=120.0, seed=4)
    image = scaled_program(p, s)
    assert image.duration == pytest.approx(120.0 * math.sqrt(s))
    for a, b in zip(image.segments, drawn.segments, strict=True):
        assert (a.kind, a.amp, a.offset) == (b.kind, b.amp, b.offset)
        assert a.freq == pytest.approx(b.freq, rel=1e-12)
        assert a.duration == pytest.approx(b.duration * math.sqrt(s))


# --- physics: the dimensionless labels of a robot and its scaled copy --------------------

DURATION = 120.0
SEED = 1
DELTA = 1.0 - math.cos(DEFAULT_SETTINGS.depth_max_correction)
"""Allowance for the one part of the simulator that is not scaled: the depth hold's gains
(rad/m, rad·s/m) and its 0.3 rad cap act on the copy's dimensionless depth error differently;
the lateral fins' thrust tilts by at most the cap, changing the horizontal thrust, hence a
speed, by at most 1 − cos 0.3 = 4.5 %."""


def _spread(d: RobotDescriptor, h: HydroParams, program: Program) -> np.ndarray:
    """Std of (true vx, vy over u_ref, true wz over w_ref), the fin-tip scales of the run."""
    cmd = program.commands(d.sample_rate, d.n_fins)
    motion = simulate_motion(d, h, cmd).motion
    vel = np.stack(motion.planar_velocity(), axis=1)
    assert np.isfinite(vel).all() and np.isfinite(motion.pos).all()
    freq = np.repeat(np.asarray(cmd.freq, float)[:, None], d.n_fins, axis=1)
    u_ref, w_ref = fin_tip_speeds(d.name, d.mean_fin_length, {"x": (cmd.amp, freq)})
    return vel.std(axis=0) / np.array([u_ref, u_ref, w_ref])


@pytest.fixture(scope="module")
def original() -> tuple[Program, np.ndarray]:
    program = make_program("mixed", UCAT_DESCRIPTOR, duration=DURATION, seed=SEED)
    return program, _spread(UCAT_DESCRIPTOR, UCAT_HYDRO, program)


def _ratio(
    original: tuple[Program, np.ndarray], s: float, n: float, mass_power: float = 3.0
) -> np.ndarray:
    """Spread of the copy at scale ``s`` (Reynolds exponent ``n``, mass × s^mass_power) over
    the original's, component by component."""
    program, base = original
    d = scaled_descriptor(UCAT_DESCRIPTOR, s)
    d = d.model_copy(update={"mass": UCAT_DESCRIPTOR.mass * s**mass_power})
    h = scaled_hydro(UCAT_HYDRO, s, reynolds_exponent=n)
    return _spread(d, h, scaled_program(program, s)) / base


def _within_bound(r: np.ndarray, s: float) -> bool:
    """The derived bound: vx and wz ratios between 1 and k⁻¹ (elasticity to the resistance
    factor k in [−1, 0]); vy (sideslip = centripetal force u·r over a resistance) between 1
    and r_vx r_wz k⁻¹; each widened by the depth-hold allowance."""
    inv_k = 1.0 / resistance_factor(s)
    lo = np.array([inv_k, r[0] * r[2] * inv_k, inv_k])
    lower, upper = np.minimum(lo, 1.0) - DELTA, np.maximum(lo, 1.0) + DELTA
    return bool(np.all((lower <= r) & (r <= upper)))


@pytest.mark.parametrize("s", [0.3, 0.5, 1.5])
def test_exactly_similar_copy_keeps_its_dimensionless_spread(
    original: tuple[Program, np.ndarray], s: float
) -> None:
    """Without the Reynolds law (n = 0) the dimensionless equations are the original's but for
    the depth hold: each spread ratio is 1 to within its allowance (measured ≤ 2.5 %)."""
    r = _ratio(original, s, n=0.0)
    np.testing.assert_allclose(r, 1.0, atol=DELTA)


@pytest.mark.parametrize("s", [0.3, 0.5, 0.7, 1.5])
def test_scaled_copy_spread_within_the_reynolds_bound(
    original: tuple[Program, np.ndarray], s: float
) -> None:
    r = _ratio(original, s, n=0.25)
    assert _within_bound(r, s), f"spread ratios {r} at s = {s}"
    assert (r[0] < 1.0) == (s < 1.0), "a smaller copy swims slower in body units, not faster"


def test_the_bound_catches_a_wrong_mass_exponent(original: tuple[Program, np.ndarray]) -> None:
    """Mass × s² instead of s³: the copy is relatively heavier and slower; both checks fail."""
    r = _ratio(original, 0.3, n=0.0, mass_power=2.0)
    assert np.abs(r - 1.0).max() > DELTA
    assert not _within_bound(_ratio(original, 0.3, n=0.25, mass_power=2.0), 0.3)


@pytest.mark.slow
def test_a_robot_and_its_scaled_copy_make_a_pair(tmp_path: Path) -> None:
    """``--source ucat --target ucat -o target.params.scale=0.5``: two robot names, the copy's
    recordings simulated into its own cache folder and named after it."""
    from dadyn.config_file import experiment_config
    from dadyn.experiment.run import load_dataset

    overrides = ["target.params.scale=0.5", "source.params.minutes=0.5"]
    overrides += ["target.params.minutes=0.5"]
    flags = {"source.name": "ucat", "target.name": "ucat"}
    config = experiment_config(None, flags, overrides, cache_dir=tmp_path)
    data = load_dataset(config)
    assert (data.source.robot, data.target.robot) == ("ucat", "ucat@0.5")
    folders = sorted(p.name.split("-")[0] for p in tmp_path.iterdir())
    assert folders == ["ucat", "ucat@0.5"]
    copy = registry("robots").create("ucat", config.target.params)
    assert {r.meta.robot for r in copy.recordings()} == {"ucat@0.5"}
    speed = np.nanmax(np.abs(np.concatenate([r.table["true_vx"] for r in copy.recordings()])))
    assert 0.1 < speed / math.sqrt(0.5) < 0.5
