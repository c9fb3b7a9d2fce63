"""Simulated datasets: the recording plan, parallel simulation and the on-disk cache.

A dataset of ``minutes`` holds training recordings of about :data:`TRAIN_CHUNK_MINUTES` each
(``train-000``, ...), one validation recording (``val-000``) and three held-out test recordings
(``test-000..002``), each a different seeded mixed program. :func:`simulate_dataset` writes one
into a folder (the library side of ``dadyn simulate``); :func:`default_dataset` keeps the
built-in robots' datasets in a cache keyed by a hash of the descriptor, hydrodynamics, simulator
version and settings, seed and plan, built in a temporary folder and renamed into place whole,
so a half-written cache is never read.

Every dataset folder carries a manifest, ``dataset.json``, listing each file with its size, row
count (tables) and SHA-256. A cached folder is checked against it on every load; a missing,
truncated, corrupt, unreadable or extra file makes the dataset be simulated again, with a
:class:`CacheWarning` saying which file and why, so that a damaged cache is never read partly.
A build is crash-safe: pool workers are killed with the process that started them, and the next
build removes the temporary folders of builds whose process died.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import multiprocessing
import os
import shutil
import signal
import sys
import threading
import time
import uuid
import warnings
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from dadyn.data.io import read_recording_folder, sidecar_path, write_recording
from dadyn.data.recording import Recording
from dadyn.errors import Notice
from dadyn.paths import CACHE_ENV, cache_home
from dadyn.robot import RobotDescriptor
from dadyn.sim.params import (
    DEFAULT_SENSOR_MODEL,
    DEFAULT_SETTINGS,
    HydroParams,
    SensorModel,
    SimSettings,
)
from dadyn.sim.plan import (
    N_TEST,
    TEST_MINUTES,
    TRAIN_CHUNK_MINUTES,
    VAL_MINUTES,
    PlannedRecording,
    SplitMinutes,
    dataset_plan,
    resolve_splits,
)
from dadyn.sim.scratch import remove_stale_scratch
from dadyn.sim.version import SIM_VERSION

__all__ = [
    "CACHE_ENV",
    "MANIFEST",
    "N_TEST",
    "TEST_MINUTES",
    "TRAIN_CHUNK_MINUTES",
    "VAL_MINUTES",
    "CacheWarning",
    "FirstUseNotice",
    "PlannedRecording",
    "SplitMinutes",
    "TwinFigures",
    "cache_problems",
    "cache_root",
    "dataset_key",
    "dataset_plan",
    "default_dataset",
    "simulate_dataset",
    "total_minutes",
]

MANIFEST = "dataset.json"
"""Written last into a dataset folder; a cached folder without it is not used."""
PR_SET_PDEATHSIG = 1
"""Linux ``prctl`` option: the signal a process receives when its parent dies."""


class CacheWarning(UserWarning):
    """A cached simulated dataset failed its manifest check (and is simulated again), or an
    older cache's manifest was given its file hashes."""


class FirstUseNotice(Notice):
    """A dataset is simulated into the cache on first use: its robot, size and folder."""


@dataclass(frozen=True)
class TwinFigures:
    """A twin's hydrodynamic figures per recording id and its metadata (the figures' ranges,
    whether they were drawn): what a twin dataset adds to the cache key and the manifest."""

    per_recording: Mapping[str, HydroParams]
    metadata: Mapping[str, Any]

    def manifest(self) -> dict[str, Any]:
        """The manifest's ``twin`` entry: the metadata and each recording's figures."""
        figures = {k: h.model_dump(mode="json") for k, h in self.per_recording.items()}
        return {**self.metadata, "hydrodynamics": figures}


def dataset_key(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    *,
    minutes: float,
    seed: int,
    settings: SimSettings = DEFAULT_SETTINGS,
    sensor_model: SensorModel = DEFAULT_SENSOR_MODEL,
    twin: TwinFigures | None = None,
    splits: SplitMinutes | None = None,
) -> str:
    """Hash of everything that decides a dataset: robot, physics, version, settings, plan (and
    a twin's figures per recording and metadata)."""
    from dadyn.sim.simulate import config_hash, short_hash

    payload: dict[str, Any] = {
        "config": config_hash(descriptor, hydro, settings, sensor_model),
        "seed": seed,
        "minutes": minutes,
        "plan": [
            asdict(p) for p in dataset_plan(minutes, seed, robot=descriptor.name, splits=splits)
        ],
    }
    if twin is not None:
        payload["twin"] = twin.manifest()
    return short_hash(payload)


def cache_root() -> Path:
    """``$DADYN_CACHE_DIR/sim``, or ``~/.cache/dadyn/sim``."""
    return cache_home() / "sim"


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


def _watch_parent(parent: int) -> None:
    """Exit this process as soon as ``parent`` is no longer its parent (it died)."""
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(1)


def die_with_parent(parent: int) -> None:
    """Pool-worker initializer: the worker ends when ``parent``, the process that started it,
    dies, even by ``kill -9``, rather than waiting forever on the pool's pipe.

    On Linux the kernel sends the worker SIGKILL (``prctl(PR_SET_PDEATHSIG)``); elsewhere, or
    when ``prctl`` fails, a daemon thread polls the parent pid twice a second. A parent that
    died before this ran is caught by comparing the parent pid once the guard is armed.
    """
    armed = False
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        armed = libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    if not armed:
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    if os.getppid() != parent:
        os._exit(1)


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
    twin: TwinFigures | None = None,
    splits: SplitMinutes | None = None,
) -> list[Path]:
    """Simulate a dataset and write it as canonical Parquet recordings into ``out_dir``.

    Parameters
    ----------
    descriptor, hydro
        The robot and its hydrodynamic parameters.
    minutes
        Minutes of training data (split into recordings of about 5 min); the validation and
        test recordings of ``splits`` (default 3 min and 3 × 4 min) come on top.
    seed
        Dataset seed: every recording's program and sensor seeds derive from it.
    out_dir
        Target folder (created); it also receives ``dataset.json`` describing the dataset
        and listing each file with its size, row count and SHA-256.
    force
        Replace existing recordings; without it an existing one is an error and nothing is
        simulated.
    workers
        Processes simulating recordings in parallel (1: in this process).
    settings, sensor_model
        Simulator settings and error-process shapes.
    twin
        A twin's figures per recording (:mod:`dadyn.sim.twin`), used instead of ``hydro``, and
        its metadata, both written into the manifest.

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
    plan = dataset_plan(minutes, seed, robot=descriptor.name, splits=splits)
    paths = [out / f"{p.recording_id}.parquet" for p in plan]
    if not force:
        _refuse_existing(out, paths)
    out.mkdir(parents=True, exist_ok=True)
    chosen = dict(twin.per_recording) if twin is not None else {}
    tasks = [
        (descriptor, chosen.get(p.recording_id, hydro), p, path, force, settings, sensor_model)
        for p, path in zip(plan, paths, strict=True)
    ]
    order = sorted(range(len(tasks)), key=lambda i: -plan[i].minutes)
    _run_tasks([tasks[i] for i in order], workers, lambda: warm_up(descriptor, hydro, settings))
    key = dataset_key(
        descriptor, hydro, minutes=minutes, seed=seed, settings=settings,
        sensor_model=sensor_model, twin=twin, splits=splits,
    )  # fmt: skip
    extra = {"twin": twin.manifest()} if twin is not None else None
    _write_manifest(
        out, descriptor.name, seed=seed, minutes=minutes, key=key, plan=plan, extra=extra
    )
    return paths


def _run_tasks(tasks: list[Any], workers: int, warm: Callable[[], None]) -> None:
    """Simulate ``tasks`` in order, in this process (``workers`` ≤ 1) or in a pool of worker
    processes started after ``warm`` (the kernel compiled once, before they fork)."""
    if workers <= 1:
        for task in tasks:
            _simulate_one(task)
        return
    warm()
    with ProcessPoolExecutor(
        max_workers=workers,
        mp_context=_context(),
        initializer=die_with_parent,
        initargs=(os.getpid(),),
    ) as pool:
        list(pool.map(_simulate_one, tasks))


def _refuse_existing(out: Path, paths: list[Path]) -> None:
    """Raise :class:`FileExistsError` naming every recording, sidecar or manifest in the way."""
    existing = [q for p in paths for q in (p, p.with_suffix(".json")) if q.exists()] + (
        [out / MANIFEST] if (out / MANIFEST).exists() else []
    )
    if existing:
        from dadyn.atomic import exists_error

        raise exists_error(*existing)


def _sha256(path: Path) -> str:
    with path.open("rb") as handle:
        return hashlib.file_digest(handle, "sha256").hexdigest()


def _file_entries(paths: list[Path]) -> list[dict[str, object]]:
    """Name, size, row count (tables) and SHA-256 of each table and its sidecar."""
    import pyarrow.parquet as pq

    entries: list[dict[str, object]] = []
    for table in paths:
        rows = pq.read_metadata(table).num_rows
        for path in (table, sidecar_path(table)):
            entry: dict[str, object] = {"name": path.name, "bytes": path.stat().st_size}
            if path == table:
                entry["rows"] = rows
            entry["sha256"] = _sha256(path)
            entries.append(entry)
    return entries


def _write_manifest(
    out: Path,
    robot: str,
    *,
    seed: int,
    minutes: float,
    key: str,
    plan: list[PlannedRecording],
    extra: Mapping[str, Any] | None = None,
) -> None:
    """Write ``dataset.json`` (robot, simulator version, seed, minutes, key, plan, a twin's
    ``extra`` entries and the files with their sizes, row counts and hashes), last."""
    manifest = {
        "robot": robot,
        "simulator": "dadyn.sim",
        "sim_version": SIM_VERSION,
        "seed": seed,
        "minutes": minutes,
        "key": key,
        "recordings": [asdict(p) for p in plan],
        **dict(extra or {}),
        "files": _file_entries([out / f"{p.recording_id}.parquet" for p in plan]),
    }
    from dadyn.atomic import atomic_write_text

    atomic_write_text(out / MANIFEST, json.dumps(manifest, indent=2) + "\n", force=True)


def _file_problem(folder: Path, entry: dict[str, object]) -> str | None:
    """What is wrong with one file listed in the manifest, or ``None``."""
    name = str(entry["name"])
    path = folder / name
    if not path.is_file():
        return f"{name} is missing"
    size, expected = path.stat().st_size, int(entry["bytes"])  # type: ignore[call-overload]
    if size < expected:
        return f"{name} is truncated ({size} of {expected} bytes)"
    if size > expected:
        return f"{name} has grown ({size} bytes, {expected} expected)"
    if _sha256(path) != entry["sha256"]:
        return f"{name} is corrupt (its SHA-256 differs from {MANIFEST})"
    return None


def cache_problems(folder: Path | str, key: str) -> list[str] | None:
    """Check a cached dataset folder against its manifest.

    Parameters
    ----------
    folder
        The dataset folder.
    key
        Its expected :func:`dataset_key`.

    Returns
    -------
    list[str] | None
        One line per problem (``"test-001.parquet is missing"``, ``"train-000.parquet is
        truncated (120 of 2883875 bytes)"``, ``"notes.csv is not in dataset.json"``), empty
        when every file is as written; ``None`` for a manifest without file list, written
        by a dadyn before manifests had hashes.
    """
    folder = Path(folder)
    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        files = manifest.get("files")
        if files is None:
            return None
        if manifest.get("key") != key:
            return [f"{MANIFEST} is for dataset key {manifest.get('key')!r}, not {key!r}"]
        problems = [_file_problem(folder, entry) for entry in files]
        listed = {str(entry["name"]) for entry in files} | {MANIFEST}
    except FileNotFoundError:
        return [f"{MANIFEST} is missing"]
    except (OSError, ValueError, TypeError, KeyError, AttributeError) as exc:
        return [f"{MANIFEST} is unreadable ({type(exc).__name__}: {exc})"]
    extra = sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))
    problems += [f"{name} is not in {MANIFEST}" for name in extra if name not in listed]
    return [p for p in problems if p is not None]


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
    twin: TwinFigures | None = None,
    splits: SplitMinutes | None = None,
) -> list[Recording]:
    """A robot's default simulated dataset, from the cache or simulated into it on first use
    (announced, with its size, by a :class:`FirstUseNotice`).

    The cache folder is ``<cache_dir>/<robot>-<key>`` (``cache_dir`` defaults to
    :func:`cache_root`), ``key`` = :func:`dataset_key`. A new dataset is simulated into a
    temporary sibling folder and renamed into place once complete (``dataset.json`` written
    last); a folder without its manifest is never read. When two processes build the same
    dataset at once, the first rename wins and the other discards its copy.

    A cached folder is checked with :func:`cache_problems`; a file that is missing,
    truncated, corrupt or extra makes it be simulated again, announced by a
    :class:`CacheWarning`. An older cache whose manifest lists no files is read (rebuilt, with
    the warning, when a table fails to read or a recording is missing) and given its file
    hashes (also announced). A folder that passes its check holds the bytes the simulator
    wrote, so its reading errors are raised, not rebuilt. ``twin`` as in
    :func:`simulate_dataset`.

    Returns
    -------
    list[Recording]
        The recordings, sorted by recording id, each with its split hint.
    """
    root = Path(cache_dir).expanduser() if cache_dir is not None else cache_root()
    key = dataset_key(
        descriptor,
        hydro,
        minutes=minutes,
        seed=seed,
        settings=settings,
        sensor_model=sensor_model,
        twin=twin,
        splits=splits,
    )
    folder = root / f"{descriptor.name}-{key}"
    plan = dataset_plan(minutes, seed, robot=descriptor.name, splits=splits)

    def build(problems: list[str]) -> list[Recording]:
        if problems:
            _warn_rebuild(folder, problems)
        _build(
            descriptor, hydro, folder, minutes, seed, workers, settings, sensor_model,
            twin=twin, splits=splits,
        )  # fmt: skip
        return read_recording_folder(folder, descriptor=descriptor)

    if not folder.exists():
        _announce_first_use(descriptor.name, resolve_splits(splits).describe(minutes), folder)
        return build([])
    problems = cache_problems(folder, key)
    if problems:
        return build(problems)
    from dadyn.data.validate import RecordingError

    try:
        recs = read_recording_folder(folder, descriptor=descriptor)
    except RecordingError as exc:
        if problems is not None:
            raise
        return build([str(issue) for issue in exc.issues])
    if problems is None:
        ids = sorted(r.recording_id for r in recs)
        if ids != sorted(p.recording_id for p in plan):
            return build([f"it holds recordings {', '.join(ids)}, not the plan's {len(plan)}"])
        extra = {"twin": twin.manifest()} if twin is not None else None
        _add_hashes(folder, descriptor.name, seed, minutes, key, plan, extra)
    return recs


def _announce_first_use(robot: str, size: str, folder: Path) -> None:
    warnings.warn(
        f"simulating {robot}'s dataset on first use: {size} into {folder}",
        FirstUseNotice,
        stacklevel=3,
    )


def _add_hashes(
    folder: Path,
    robot: str,
    seed: int,
    minutes: float,
    key: str,
    plan: list[PlannedRecording],
    extra: dict[str, Any] | None,
) -> None:
    """Give an older cache's manifest its file hashes, announced by a :class:`CacheWarning`."""
    try:
        _write_manifest(folder, robot, seed=seed, minutes=minutes, key=key, plan=plan, extra=extra)
        done = "their hashes were added"
    except OSError as exc:
        done = f"their hashes could not be added ({exc.strerror or exc})"
    warnings.warn(
        f"simulated-data cache {folder}: {MANIFEST} had no file hashes (written by an "
        f"older dadyn); the recordings read cleanly and {done}",
        CacheWarning,
        stacklevel=3,
    )


MAX_LISTED = 3
"""Problems named in a rebuild message; more are counted."""


def _warn_rebuild(folder: Path, problems: list[str]) -> None:
    listed = "; ".join(problems[:MAX_LISTED])
    if len(problems) > MAX_LISTED:
        listed += f"; and {len(problems) - MAX_LISTED} more"
    warnings.warn(
        f"simulated-data cache {folder}: {listed}; simulating the dataset again",
        CacheWarning,
        stacklevel=4,
    )


def _scratch(folder: Path, kind: str) -> Path:
    return folder.parent / f".{folder.name}.{kind}-{os.getpid()}-{uuid.uuid4().hex[:8]}"


def _build(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    folder: Path,
    minutes: float,
    seed: int,
    workers: int,
    settings: SimSettings,
    sensor_model: SensorModel,
    *,
    twin: TwinFigures | None = None,
    splits: SplitMinutes | None = None,
) -> None:
    """Simulate the dataset into a temporary folder and put it in place of ``folder``; a
    ``folder`` that meanwhile passes its check (another process built it) is kept."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_scratch(folder.parent)
    tmp = _scratch(folder, "tmp")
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
            twin=twin,
            splits=splits,
        )
        key = folder.name.rsplit("-", 1)[1]
        if folder.exists() and cache_problems(folder, key) != []:
            stale = _scratch(folder, "stale")
            os.rename(folder, stale)
            shutil.rmtree(stale, ignore_errors=True)
        try:
            os.rename(tmp, folder)
        except OSError:
            if cache_problems(folder, key) != []:
                raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def total_minutes(minutes: float, splits: SplitMinutes | None = None) -> float:
    """Minutes simulated for a dataset with ``minutes`` of training data."""
    return resolve_splits(splits).total(minutes)
