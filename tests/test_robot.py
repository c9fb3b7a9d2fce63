"""Robot descriptors: validation, derived figures and the paper's scale ratios."""

from __future__ import annotations

import math
import pickle
import re

import pytest
from pydantic import ValidationError

from dadyn import registry as reg
from dadyn.data.recording import Recording
from dadyn.fin_layout import cat_descriptor
from dadyn.plugin import PluginConfig
from dadyn.robot import (
    FinSpec,
    MissingRobotParameter,
    Robot,
    RobotDescriptor,
    deg_per_hour,
    micro_g,
    recordings_as,
)
from dadyn.sim.robot import FixedSimulatedRobot, simulated_robot
from dadyn_microcat import MICROCAT_DESCRIPTOR
from dadyn_ucat import UCAT_DESCRIPTOR


def test_paper_scale_ratios() -> None:
    r = UCAT_DESCRIPTOR.scale_ratios(MICROCAT_DESCRIPTOR)
    assert round(r.length, 2) == 3.33
    assert round(r.diameter, 2) == 2.5
    assert round(r.fin_area, 2) == 4.0
    assert round(r.mass, 2) == 14.67
    assert r.fin_length == pytest.approx(0.20 / 0.11)


def test_ratios_invert() -> None:
    a = UCAT_DESCRIPTOR.scale_ratios(MICROCAT_DESCRIPTOR)
    b = MICROCAT_DESCRIPTOR.scale_ratios(UCAT_DESCRIPTOR)
    assert a.mass * b.mass == pytest.approx(1.0)
    assert a.length * b.length == pytest.approx(1.0)


def test_paper_figures() -> None:
    for d, amp, fin_len in ((UCAT_DESCRIPTOR, 1.25, 0.20), (MICROCAT_DESCRIPTOR, 0.96, 0.11)):
        assert d.n_fins == 4
        lateral = [f for f in d.fins if f.role == "lateral"]
        vertical = [f for f in d.fins if f.role == "vertical"]
        assert len(lateral) == len(vertical) == 2
        assert all(f.offset_range == (-math.pi, math.pi) for f in lateral)
        assert all(f.offset_range == (-0.05, 0.05) for f in vertical)
        assert all(f.amplitude_range == (0.0, amp) for f in d.fins)
        assert all(f.length == fin_len for f in d.fins)
        assert all(f.chord == pytest.approx(f.area / f.length) for f in d.fins)
    assert UCAT_DESCRIPTOR.sensors.imu.has_magnetometer
    assert not MICROCAT_DESCRIPTOR.sensors.imu.has_magnetometer
    assert MICROCAT_DESCRIPTOR.sensors.imu.acc_noise_density == pytest.approx(
        12.5 * UCAT_DESCRIPTOR.sensors.imu.acc_noise_density
    )


def test_unit_helpers() -> None:
    assert deg_per_hour(3600.0) == pytest.approx(math.pi / 180)
    assert micro_g(1e6) == pytest.approx(9.80665)


def _fin(**kw: object) -> FinSpec:
    base = {
        "name": "f",
        "role": "lateral",
        "position": (0.0, 0.1, 0.0),
        "shaft_axis": (0.0, 2.0, 0.0),
        "reference_direction": (1.0, 0.0, 0.0),
        "area": 0.01,
        "length": 0.1,
        "amplitude_range": (0.0, 1.0),
        "offset_range": (-1.0, 1.0),
        "frequency_range": (0.5, 2.0),
    }
    base.update(kw)
    return FinSpec.model_validate(base)


def test_fin_axes_are_normalised() -> None:
    assert _fin().shaft_axis == (0.0, 1.0, 0.0)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"reference_direction": (0.0, 1.0, 0.0)}, "must be perpendicular to shaft_axis"),
        ({"shaft_axis": (0.0, 0.0, 0.0)}, "direction (0.0, 0.0, 0.0) has zero length"),
        ({"offset_range": (1.0, -1.0)}, "range (1.0, -1.0) has its lower bound above"),
        ({"amplitude_range": (-0.1, 1.0)}, "amplitude_range must be non-negative"),
        ({"area": 0.0}, "Input should be greater than 0"),
        ({"role": "diagonal"}, "Input should be 'lateral' or 'vertical'"),
    ],
)
def test_bad_fins_are_refused(kw: dict, message: str) -> None:
    with pytest.raises(ValidationError, match=message.replace("(", r"\(").replace(")", r"\)")):
        _fin(**kw)


def test_duplicate_fin_names_are_refused() -> None:
    data = UCAT_DESCRIPTOR.model_dump()
    data["fins"] = [data["fins"][0], data["fins"][0]]
    with pytest.raises(ValidationError, match=re.escape("duplicate fin names ['front_left']")):
        RobotDescriptor.model_validate(data)


def test_descriptor_is_frozen() -> None:
    with pytest.raises(ValidationError, match="frozen"):
        UCAT_DESCRIPTOR.mass = 1.0  # type: ignore[misc]


def test_lateral_fins_mirror() -> None:
    """Equal commands on the two lateral fins must give mirror-image thrust (y → −y)."""
    left, right = UCAT_DESCRIPTOR.fins[:2]
    assert left.position[1] == -right.position[1]
    # a pseudo-vector mirrored in the x–z plane: (ax, ay, az) → (−ax, ay, −az)
    assert left.shaft_axis == pytest.approx(
        (-right.shaft_axis[0], right.shaft_axis[1], -right.shaft_axis[2])
    )


def test_robot_plugins_give_their_descriptor() -> None:
    assert reg.robots.create("ucat").descriptor() is UCAT_DESCRIPTOR
    assert reg.robots.create("microcat").descriptor() is MICROCAT_DESCRIPTOR


def test_cat_descriptor_places_the_fins_on_its_own_hull() -> None:
    """Fin roots at ±0.3·length on the hull surface, from the descriptor's own dimensions."""
    fields = {**UCAT_DESCRIPTOR.model_dump(exclude={"fins"}), "length": 0.4, "hull_diameter": 0.16}
    fin = {"fin_area": 0.01, "fin_length": 0.1, "amplitude_max": 1.0, "frequency_range": (0.5, 2.0)}
    d = cat_descriptor(**fin, **fields)
    assert sorted({f.position[0] for f in d.fins}) == pytest.approx([-0.12, 0.12])
    assert all(math.hypot(f.position[1], f.position[2]) == pytest.approx(0.08) for f in d.fins)
    assert {f.amplitude_range for f in d.fins} == {(0.0, 1.0)}
    del fields["hull_diameter"]
    with pytest.raises(TypeError, match="cat_descriptor needs the hull's hull_diameter"):
        cat_descriptor(**fin, **fields)


def test_fixed_simulated_robot_needs_both_constants() -> None:
    with pytest.raises(TypeError, match="Half must set the class attribute"):

        class Half(FixedSimulatedRobot):
            name = "half"
            robot_descriptor = UCAT_DESCRIPTOR


def test_simulated_robot_names_a_missing_or_unsimulated_robot() -> None:
    assert simulated_robot("microcat").descriptor() is MICROCAT_DESCRIPTOR
    with pytest.raises(ValueError, match="unknown robots plugin 'nocat'"):
        simulated_robot("nocat")


class _LogOnly(Robot):
    name = "logonly"

    def __init__(self, config: PluginConfig) -> None:
        self.config = config

    def descriptor(self) -> RobotDescriptor:
        return UCAT_DESCRIPTOR

    def recordings(self) -> list[Recording]:
        return []


def test_simulated_robot_refuses_a_robot_without_hydrodynamics() -> None:
    with (
        reg.robots.registered(_LogOnly),
        pytest.raises(ValueError, match="robot 'logonly' is not simulated"),
    ):
        simulated_robot("logonly")


class _NeedsFolder(_LogOnly):
    name = "needsfolder"

    def recordings(self) -> list[Recording]:
        raise MissingRobotParameter("needsfolder", "data_dir", "reads its logs from a folder")


def test_a_missing_parameter_is_named_by_the_key_of_the_robots_role() -> None:
    robot = _NeedsFolder(PluginConfig())
    with pytest.raises(MissingRobotParameter) as plain:
        robot.recordings()
    assert str(plain.value) == (
        "robot 'needsfolder' reads its logs from a folder: set source.params.data_dir or "
        "target.params.data_dir"
    )
    for role in ("source", "target"):
        with pytest.raises(MissingRobotParameter) as named:
            recordings_as(robot, role)
        assert str(named.value) == (
            f"robot 'needsfolder' reads its logs from a folder: set {role}.params.data_dir "
            f"(-o {role}.params.data_dir=...)"
        )
        copy = pickle.loads(pickle.dumps(named.value))
        assert str(copy) == str(named.value) and copy.role == role
    assert recordings_as(_LogOnly(PluginConfig()), "source") == []
