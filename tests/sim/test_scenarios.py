"""Command programs: seeded, within the robot's ranges, covering them, smooth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dadyn.robot import RobotDescriptor
from dadyn.sim.params import HydroParams
from dadyn.sim.scenarios import SCENARIOS, Commands, Program, make_program, steady_program


def _commands(
    descriptor: RobotDescriptor, name: str, seconds: float, seed: int
) -> tuple[Program, Commands]:
    program = make_program(name, descriptor, duration=seconds, seed=seed)
    return program, program.commands(descriptor.sample_rate, descriptor.n_fins)


def test_programs_are_seeded(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    descriptor, _ = robot
    _, a = _commands(descriptor, "mixed", 120.0, 5)
    _, b = _commands(descriptor, "mixed", 120.0, 5)
    _, c = _commands(descriptor, "mixed", 120.0, 6)
    assert np.array_equal(a.amp, b.amp) and np.array_equal(a.offset, b.offset)
    assert not np.array_equal(a.amp, c.amp)


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_scenario_stays_in_range_and_lasts_its_duration(
    robot: tuple[RobotDescriptor, HydroParams], name: str
) -> None:
    descriptor, _ = robot
    program, cmd = _commands(descriptor, name, 90.0, 1)
    assert program.duration == pytest.approx(90.0)
    assert cmd.time[-1] == pytest.approx(90.0)
    assert np.all(np.diff(cmd.time) > 0)
    for i, fin in enumerate(descriptor.fins):
        lo, hi = fin.amplitude_range
        assert lo - 1e-12 <= cmd.amp[:, i].min() and cmd.amp[:, i].max() <= hi + 1e-12
        lo, hi = fin.offset_range
        assert lo - 1e-12 <= cmd.offset[:, i].min() and cmd.offset[:, i].max() <= hi + 1e-12
        lo, hi = fin.frequency_range
        assert lo - 1e-12 <= cmd.freq.min() and cmd.freq.max() <= hi + 1e-12


def test_mixed_programs_cover_the_command_ranges(
    robot: tuple[RobotDescriptor, HydroParams],
) -> None:
    """Over 20 minutes every tenth of the amplitude and frequency range and every twelfth of the
    lateral offset range [−π, π] is visited, and all the scenario kinds occur."""
    descriptor, _ = robot
    program, cmd = _commands(descriptor, "mixed", 1200.0, 0)
    fin = descriptor.fins[0]
    lateral = [i for i, f in enumerate(descriptor.fins) if f.role == "lateral"]
    vertical = [i for i, f in enumerate(descriptor.fins) if f.role == "vertical"]
    checks = [
        (cmd.amp.ravel(), (0.0, fin.amplitude_range[1]), 10),
        (cmd.freq, fin.frequency_range, 10),
        (cmd.offset[:, lateral].ravel(), (-math.pi, math.pi), 12),
        (cmd.offset[:, vertical].ravel(), descriptor.fins[vertical[0]].offset_range, 4),
    ]
    for values, span, bins in checks:
        counts, _ = np.histogram(values, bins=bins, range=span)
        assert np.all(counts > 0), (span, counts)
    kinds = {s.kind.split("-")[0] for s in program.segments}
    assert {"forward", "turn", "backward", "hover", "heave", "bank"} <= kinds


def test_turns_go_both_ways(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    descriptor, _ = robot
    left, _ = _commands(descriptor, "turn-left", 60.0, 2)
    right, _ = _commands(descriptor, "turn-right", 60.0, 2)
    assert all(s.kind.endswith("left") for s in left.segments)
    assert all(s.kind.endswith("right") for s in right.segments)


def test_commands_change_smoothly(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    """Segment changes ramp over ≥ 0.5 s: no step larger than a smoothstep's steepest."""
    descriptor, _ = robot
    _, cmd = _commands(descriptor, "mixed", 600.0, 4)
    dt = 1.0 / descriptor.sample_rate
    max_rate = 1.5 / 0.5
    assert np.abs(np.diff(cmd.offset, axis=0)).max() <= max_rate * 2 * math.pi * dt
    assert np.abs(np.diff(cmd.amp, axis=0)).max() <= max_rate * 1.25 * dt
    span = np.ptp(descriptor.fins[0].frequency_range)
    assert np.abs(np.diff(cmd.freq)).max() <= max_rate * span * dt


def test_steady_program_ramps_from_rest(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    descriptor, _ = robot
    cmd = steady_program(descriptor, duration=5.0, amp=0.5, freq=1.0).commands(50.0, 4)
    assert np.all(cmd.amp[0] == 0.0)
    assert np.all(cmd.amp[-1] == 0.5)
    assert cmd.phase[-1] == pytest.approx(2 * math.pi * 5.0)
