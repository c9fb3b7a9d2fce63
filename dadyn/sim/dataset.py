"""Simulated datasets: the recording plan, parallel simulation and the on-disk cache.

A dataset of ``minutes`` holds training recordings of about :data:`TRAIN_CHUNK_MINUTES` each
(``train-000``, ...), one validation recording (``val-000``) and three held-out test recordings
(``test-000..002``), each a different seeded mixed program. :func:`simulate_dataset` writes one
into a folder (the library side of ``dadyn simulate``); :func:`default_dataset` keeps the
built-in robots' datasets in a cache keyed by a hash of the descriptor, hydrodynamics, simulator
version and settings, seed and plan, built in a temporary folder and renamed into place whole,
so a half-written cache is never read.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import shutil
import sys
import uuid
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from dadyn.data.io import read_recording_folder, write_recording
from dadyn.data.recording import Recording, Split
from dadyn.robot import RobotDescriptor
from dadyn.sim.params import (
    DEFAULT_SENSOR_MODEL,
    DEFAULT_SETTINGS,
    HydroParams,
    SensorModel,
    SimSettings,
)
from dadyn.sim.version import SIM_VERSION

TRAIN_CHUNK_MINUTES = 5.0
VAL_MINUTES = 3.0
TEST_MINUTES = 4.0
N_TEST = 3
MANIFEST = "dataset.json"
"""Written last into a dataset folder; a cached folder without it is not used."""
CACHE_ENV = "DADYN_CACHE_DIR"

_SPLIT_CODE = {"train": 0, "val": 1, "test": 2}


@dataclass(frozen=True)
class PlannedRecording:
    """One recording of a dataset plan."""

    recording_id: str
    split: Split
    minutes: float
    scenario: str
    program_seed: int
    seed: int


def _robot_code(robot: str) -> int:
    return int.from_bytes(hashlib.sha256(robot.encode()).digest()[:4], "little")


def dataset_plan(minutes: float, seed: int, *, robot: str) -> list[PlannedRecording]:
    """The recordings of ``robot``'s dataset with ``minutes`` of training data.

    Seeds come from ``SeedSequence([seed, robot, split, index])``: two robots get independent
    programs (as two real robots swim different trajectories), and adding training minutes
    leaves the validation and test recordings unchanged.
    """
    if minutes <= 0:
        raise ValueError(f"minutes must be positive, got {minutes}")
    n_train = max(1, round(minutes / TRAIN_CHUNK_MINUTES))
    parts: list[tuple[Split, int, float]] = [
        ("train", i, minutes / n_train) for i in range(n_train)
    ]
    parts += [("val", 0, VAL_MINUTES)]
    parts += [("test", i, TEST_MINUTES) for i in range(N_TEST)]
    plan = []
    for split, i, length in parts:
        program_seed, sensor_seed = np.random.SeedSequence(
            [seed, _robot_code(robot), _SPLIT_CODE[split], i]
        ).generate_state(2)
        plan.append(
            PlannedRecording(
                recording_id=f"{split}-{i:03d}",
                split=split,
                minutes=length,
                scenario="mixed",
                program_seed=int(program_seed),
                seed=int(sensor_seed),
            )
        )
    return plan


def dataset_key(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    *,
    minutes: float,
    seed: int,
    settings: SimSettings = DEFAULT_SETTINGS,
    sensor_model: SensorModel = DEFAULT_SENSOR_MODEL,
) -> str:
    """Hash of everything that decides a dataset: robot, physics, version, settings, plan."""
    from dadyn.sim.simulate import config_hash, short_hash

    return short_hash(
        {
            "config": config_hash(descriptor, hydro, settings, sensor_model),
            "seed": seed,
            "minutes": minutes,
            "plan": [asdict(p) for p in dataset_plan(minutes, seed, robot=descriptor.name)],
        }
    )


def cache_root() -> Path:
    """``$DADYN_CACHE_DIR/sim``, or ``~/.cache/dadyn/sim``."""
    env = os.environ.get(CACHE_ENV)
    base = Path(env).expanduser() if env else Path.home() / ".cache" / "dadyn"
    return base / "sim"


def _simulate_one(
    task: tuple[
        RobotDescriptor, HydroParams, PlannedRecording, Path, bool, SimSettings, SensorModel
    ],
) -> Path:
    from dadyn.sim.scenarios import make_program
    from dadyn.sim.simulate import simulate_recording

    descriptor, hydro, planned, path, force, settings, sensor_model = task
    program = make_program(
        planned.scenario, descriptor, duration=60.0 * planned.minutes, seed=planned.program_seed
    )
    rec = simulate_recording(
        descriptor,
        hydro,
        program,
        seed=planned.seed,
        recording_id=planned.recording_id,
        split=planned.split,
        settings=settings,
        sensor_model=sensor_model,
    )
    return write_recording(rec, path, force=force)


def warm_up(descriptor: RobotDescriptor, hydro: HydroParams, settings: SimSettings) -> None:
    """Compile (or load from numba's cache) the kernel once, before worker processes fork."""
    from dadyn.sim.scenarios import steady_program
    from dadyn.sim.simulate import simulate_motion

    program = steady_program(descriptor, duration=0.2, amp=0.0, freq=1.0)
    commands = program.commands(descriptor.sample_rate, descriptor.n_fins)
    simulate_motion(descriptor, hydro, commands, settings=settings)


def _context() -> multiprocessing.context.BaseContext:
    """Fork on Linux (workers inherit the compiled kernel), spawn elsewhere."""
    return multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")


def simulate_dataset(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    *,
    minutes: float,
    seed: int,
    out_dir: Path | str,
    force: bool = False,
    workers: int = 2,
    settings: SimSettings = DEFAULT_SETTINGS,
    sensor_model: SensorModel = DEFAULT_SENSOR_MODEL,
) -> list[Path]:
    """Simulate a dataset and write it as canonical Parquet recordings into ``out_dir``.

    Parameters
    ----------
    descriptor, hydro
        The robot and its hydrodynamic parameters.
    minutes
        Minutes of training data (split into recordings of about 5 min); validation (3 min)
        and test (3 × 4 min) recordings come on top.
    seed
        Dataset seed: every recording's program and sensor seeds derive from it.
    out_dir
        Target folder (created); it also receives ``dataset.json`` describing the dataset.
    force
        Replace existing recordings; without it an existing one is an error and nothing is
        simulated.
    workers
        Processes simulating recordings in parallel (1: in this process).
    settings, sensor_model
        Simulator settings and error-process shapes.

    Returns
    -------
    list[Path]
        The written tables, in plan order.

    Raises
    ------
    FileExistsError
        A target exists and ``force`` is false.
    """
    out = Path(out_dir)
    plan = dataset_plan(minutes, seed, robot=descriptor.name)
    paths = [out / f"{p.recording_id}.parquet" for p in plan]
    if not force:
        _refuse_existing(out, paths)
    out.mkdir(parents=True, exist_ok=True)
    tasks = [
        (descriptor, hydro, p, path, force, settings, sensor_model)
        for p, path in zip(plan, paths, strict=True)
    ]
    order = sorted(range(len(tasks)), key=lambda i: -plan[i].minutes)
    if workers <= 1:
        for i in order:
            _simulate_one(tasks[i])
    else:
        warm_up(descriptor, hydro, settings)
        with ProcessPoolExecutor(max_workers=workers, mp_context=_context()) as pool:
            list(pool.map(_simulate_one, [tasks[i] for i in order]))
    key = dataset_key(
        descriptor, hydro, minutes=minutes, seed=seed, settings=settings, sensor_model=sensor_model
    )
    _write_manifest(out, descriptor.name, seed=seed, minutes=minutes, key=key, plan=plan)
    return paths


def _refuse_existing(out: Path, paths: list[Path]) -> None:
    """Raise :class:`FileExistsError` naming every recording, sidecar or manifest in the way."""
    existing = [q for p in paths for q in (p, p.with_suffix(".json")) if q.exists()] + (
        [out / MANIFEST] if (out / MANIFEST).exists() else []
    )
    if existing:
        from dadyn.atomic import exists_error

        raise exists_error(*existing)


def _write_manifest(
    out: Path, robot: str, *, seed: int, minutes: float, key: str, plan: list[PlannedRecording]
) -> None:
    """Write ``dataset.json`` (robot, simulator version, seed, minutes, key, plan), last."""
    manifest = {
        "robot": robot,
        "simulator": "dadyn.sim",
        "sim_version": SIM_VERSION,
        "seed": seed,
        "minutes": minutes,
        "key": key,
        "recordings": [asdict(p) for p in plan],
    }
    from dadyn.atomic import atomic_write_text

    atomic_write_text(out / MANIFEST, json.dumps(manifest, indent=2) + "\n", force=True)


def default_dataset(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    *,
    seed: int,
    minutes: float,
    cache_dir: Path | str | None = None,
    workers: int = 2,
    settings: SimSettings = DEFAULT_SETTINGS,
    sensor_model: SensorModel = DEFAULT_SENSOR_MODEL,
) -> list[Recording]:
    """A robot's default simulated dataset, from the cache or simulated into it on first use.

    The cache folder is ``<cache_dir>/<robot>-<key>`` (``cache_dir`` defaults to
    :func:`cache_root`), ``key`` = :func:`dataset_key`. A new dataset is simulated into a
    temporary sibling folder and renamed into place once complete (``dataset.json`` written
    last); a folder without its manifest is never read. When two processes build the same
    dataset at once, the first rename wins and the other discards its copy.

    Returns
    -------
    list[Recording]
        The recordings, sorted by recording id, each with its split hint.
    """
    root = Path(cache_dir).expanduser() if cache_dir is not None else cache_root()
    key = dataset_key(
        descriptor, hydro, minutes=minutes, seed=seed, settings=settings, sensor_model=sensor_model
    )
    folder = root / f"{descriptor.name}-{key}"
    if not (folder / MANIFEST).is_file():
        _build(descriptor, hydro, folder, minutes, seed, workers, settings, sensor_model)
    return read_recording_folder(folder, descriptor=descriptor)


def _build(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    folder: Path,
    minutes: float,
    seed: int,
    workers: int,
    settings: SimSettings,
    sensor_model: SensorModel,
) -> None:
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = folder.parent / f".{folder.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    try:
        simulate_dataset(
            descriptor,
            hydro,
            minutes=minutes,
            seed=seed,
            out_dir=tmp,
            workers=workers,
            settings=settings,
            sensor_model=sensor_model,
        )
        if folder.exists() and not (folder / MANIFEST).is_file():
            stale = folder.parent / f".{folder.name}.stale-{uuid.uuid4().hex[:8]}"
            os.rename(folder, stale)
            shutil.rmtree(stale, ignore_errors=True)
        try:
            os.rename(tmp, folder)
        except OSError:
            if not (folder / MANIFEST).is_file():
                raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def total_minutes(minutes: float) -> float:
    """Minutes simulated for a dataset with ``minutes`` of training data."""
    return minutes + VAL_MINUTES + N_TEST * TEST_MINUTES
