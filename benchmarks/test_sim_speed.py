"""Simulator speed: one robot with sensors, and both robots' default datasets.

Targets (issue 3): 20 minutes of one robot's data, sensors and labels included, in 4 s or less
on one core (≥ 300× real time); the default datasets of both robots in 20 s or less on 2 cores.
Run with ``pytest benchmarks/test_sim_speed.py --benchmark-enable``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from dadyn.robot import RobotDescriptor
from dadyn.sim.dataset import dataset_plan, default_dataset, total_minutes
from dadyn.sim.params import HydroParams
from dadyn.sim.scenarios import make_program
from dadyn.sim.simulate import simulate_recording
from dadyn_microcat import MICROCAT_DESCRIPTOR
from dadyn_microcat.hydrodynamics import MICROCAT_HYDRO
from dadyn_ucat import UCAT_DESCRIPTOR
from dadyn_ucat.hydrodynamics import UCAT_HYDRO

MINUTES = 20.0


def _best_time(benchmark: Any, fn: Callable[[], object], rounds: int) -> float:
    """Run ``fn`` under pytest-benchmark and return the fastest wall time of the rounds."""
    times: list[float] = []

    def timed() -> object:
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
        return out

    benchmark.pedantic(timed, rounds=rounds, iterations=1, warmup_rounds=0)
    return min(times)


@pytest.mark.parametrize(
    ("descriptor", "hydro"),
    [(UCAT_DESCRIPTOR, UCAT_HYDRO), (MICROCAT_DESCRIPTOR, MICROCAT_HYDRO)],
    ids=["ucat", "microcat"],
)
def test_twenty_minutes_of_one_robot_with_sensors(
    benchmark: Any, descriptor: RobotDescriptor, hydro: HydroParams
) -> None:
    program = make_program("mixed", descriptor, duration=60.0 * MINUTES, seed=0)
    short = make_program("mixed", descriptor, duration=5.0, seed=0)
    simulate_recording(descriptor, hydro, short, seed=0, recording_id="warm", split=None)

    def run() -> object:
        return simulate_recording(
            descriptor, hydro, program, seed=0, recording_id="train-000", split="train"
        )

    best = _best_time(benchmark, run, rounds=3)
    factor = 60.0 * MINUTES / best
    benchmark.extra_info.update({"seconds": best, "real_time_factor": factor})
    assert best <= 4.0, f"{MINUTES:g} min took {best:.2f} s ({factor:.0f}× real time)"


def test_default_datasets_of_both_robots_on_two_cores(benchmark: Any, tmp_path: Path) -> None:
    counter = iter(range(1000))

    def run() -> object:
        cache = tmp_path / f"cache-{next(counter)}"
        return [
            default_dataset(d, h, seed=0, minutes=MINUTES, cache_dir=cache, workers=2)
            for d, h in ((UCAT_DESCRIPTOR, UCAT_HYDRO), (MICROCAT_DESCRIPTOR, MICROCAT_HYDRO))
        ]

    best = _best_time(benchmark, run, rounds=1)
    simulated = 2 * total_minutes(MINUTES)
    benchmark.extra_info.update(
        {
            "seconds": best,
            "simulated_minutes": simulated,
            "recordings": 2 * len(dataset_plan(MINUTES, 0, robot="ucat")),
        }
    )
    assert best <= 20.0, f"both default datasets took {best:.1f} s"
