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
import re
import shutil
import signal
import sys
import threading
import time
import uuid
import warnings
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from dadyn.data.io import read_recording_folder, sidecar_path, write_recording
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
PR_SET_PDEATHSIG = 1
"""Linux ``prctl`` option: the signal a process receives when its parent dies."""
_SCRATCH = re.compile(r"^\.(?P<name>.+)\.(?:tmp|stale)-(?P<pid>\d+)-[0-9a-f]{8}$")
"""Temporary (``tmp``) and discarded (``stale``) folders of a build, named with its pid."""


class CacheWarning(UserWarning):
    """A cached simulated dataset failed its manifest check (and is simulated again), or an
    older cache's manifest was given its file hashes."""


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
        Target folder (created); it also receives ``dataset.json`` describing the dataset
        and listing each file with its size, row count and SHA-256.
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
        with ProcessPoolExecutor(
            max_workers=workers,
            mp_context=_context(),
            initializer=die_with_parent,
            initargs=(os.getpid(),),
        ) as pool:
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
    out: Path, robot: str, *, seed: int, minutes: float, key: str, plan: list[PlannedRecording]
) -> None:
    """Write ``dataset.json`` (robot, simulator version, seed, minutes, key, plan and the
    files with their sizes, row counts and hashes), last."""
    manifest = {
        "robot": robot,
        "simulator": "dadyn.sim",
        "sim_version": SIM_VERSION,
        "seed": seed,
        "minutes": minutes,
        "key": key,
        "recordings": [asdict(p) for p in plan],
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
) -> list[Recording]:
    """A robot's default simulated dataset, from the cache or simulated into it on first use.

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
    wrote, so its reading errors are raised, not rebuilt.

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
    plan = dataset_plan(minutes, seed, robot=descriptor.name)

    def build(problems: list[str]) -> list[Recording]:
        if problems:
            _warn_rebuild(folder, problems)
        _build(descriptor, hydro, folder, minutes, seed, workers, settings, sensor_model)
        return read_recording_folder(folder, descriptor=descriptor)

    if not folder.exists():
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
        try:
            _write_manifest(folder, descriptor.name, seed=seed, minutes=minutes, key=key, plan=plan)
            done = "their hashes were added"
        except OSError as exc:
            done = f"their hashes could not be added ({exc.strerror or exc})"
        warnings.warn(
            f"simulated-data cache {folder}: {MANIFEST} had no file hashes (written by an "
            f"older dadyn); the recordings read cleanly and {done}",
            CacheWarning,
            stacklevel=2,
        )
    return recs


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


def _start_time(pid: int) -> float | None:
    """When process ``pid`` started (seconds since the epoch, from ``/proc``), or ``None``."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        boot = next(
            float(line.split()[1])
            for line in Path("/proc/stat").read_text().splitlines()
            if line.startswith("btime ")
        )
        return boot + int(fields[19]) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, StopIteration):
        return None


def _owner_alive(pid: int, written: float) -> bool:
    """Whether the build process ``pid`` of a folder last written at ``written`` still runs:
    the pid is live and, where its start time is known, started before that write (else the
    pid was reused by another process)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    started = _start_time(pid)
    return started is None or started <= written


def remove_stale_scratch(root: Path | str) -> list[Path]:
    """Remove the temporary and discarded folders of builds whose process is dead.

    A build works in ``.<robot>-<key>.tmp-<pid>-<hex>`` (and discards a damaged dataset as
    ``.stale-``); a build killed by ``kill -9`` leaves its folder behind. One whose pid is no
    live process, or is a process that started after the folder was last written (a reused
    pid), is removed; this process's own and other live builds' folders are kept.

    Returns
    -------
    list[Path]
        The removed folders.
    """
    removed = []
    for path in sorted(Path(root).glob(".*")):
        match = _SCRATCH.match(path.name)
        if match is None or not path.is_dir():
            continue
        pid = int(match["pid"])
        try:
            if pid == os.getpid() or _owner_alive(pid, path.stat().st_mtime):
                continue
        except FileNotFoundError:
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path)
    return removed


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


def total_minutes(minutes: float) -> float:
    """Minutes simulated for a dataset with ``minutes`` of training data."""
    return minutes + VAL_MINUTES + N_TEST * TEST_MINUTES
