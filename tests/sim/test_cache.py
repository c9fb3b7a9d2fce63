"""The simulated-data cache: manifest checks, rebuilds, stale temporary folders and workers
that die with their parent."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
import typer
from typer.testing import CliRunner

from dadyn import atomic
from dadyn.data.recording import Recording
from dadyn.data.validate import RecordingError
from dadyn.sim import dataset as ds
from dadyn.sim import plan as sim_plan

from .helpers import ROBOTS

BUILD = """
import sys
from dadyn.sim import dataset as ds, plan
from dadyn_microcat import MICROCAT_DESCRIPTOR
from dadyn_microcat.hydrodynamics import MICROCAT_HYDRO

plan.DEFAULT_SPLITS = plan.SplitMinutes(val=2.0, test=2.0)
ds.default_dataset(MICROCAT_DESCRIPTOR, MICROCAT_HYDRO, seed=0, minutes=10.0, cache_dir=sys.argv[1])
"""
"""A first use of the cache building a dataset of 18 simulated minutes on 2 workers."""


def _proc_state(pid: int) -> tuple[str, int] | None:
    """The state letter and parent pid of a process from ``/proc``, ``None`` when gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = stat.rsplit(")", 1)[1].split()
    return fields[0], int(fields[1])


def _children(parent: int) -> list[int]:
    pids = [int(p.name) for p in Path("/proc").iterdir() if p.name.isdigit()]
    return [pid for pid in pids if (state := _proc_state(pid)) and state[1] == parent]


def _alive(pid: int) -> bool:
    state = _proc_state(pid)
    return state is not None and state[0] not in "ZX"


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_a_killed_parallel_build_leaves_no_live_worker(tmp_path: Path) -> None:
    parent = subprocess.Popen([sys.executable, "-c", BUILD, str(tmp_path)])
    try:
        deadline = time.monotonic() + 120
        workers: list[int] = []
        while len(workers) < 2 and time.monotonic() < deadline and parent.poll() is None:
            time.sleep(0.2)
            workers = _children(parent.pid)
        assert len(workers) == 2, "the build never started its two workers"
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 5
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        survivors = [w for w in workers if _alive(w)]
    finally:
        for pid in _children(parent.pid) + locals().get("workers", []):
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
    assert survivors == []
    (scratch,) = tmp_path.iterdir()
    assert scratch.name.startswith(".microcat-") and f".tmp-{parent.pid}-" in scratch.name
    assert ds.remove_stale_scratch(tmp_path) == [scratch]
    assert list(tmp_path.iterdir()) == []


MICRO = ROBOTS["microcat"]
Built = tuple[Path, dict[str, pd.DataFrame], list[dict[str, Any]]]


SHORT_SPLITS = sim_plan.SplitMinutes(val=0.1, test=0.1)


@pytest.fixture(scope="module")
def built_once(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The cache folder of :func:`built`, simulated once for the module."""
    cache = tmp_path_factory.mktemp("built") / "cache"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(sim_plan, "DEFAULT_SPLITS", SHORT_SPLITS)
        _load(cache)
    return cache


@pytest.fixture
def built(built_once: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Built:
    """A cached dataset of a few seconds per recording (a copy of :func:`built_once`), its
    tables by recording id and its manifest's file list."""
    monkeypatch.setattr(sim_plan, "DEFAULT_SPLITS", SHORT_SPLITS)
    shutil.copytree(built_once, tmp_path / "cache")
    recs = _load(tmp_path / "cache")
    (folder,) = (tmp_path / "cache").iterdir()
    return folder, {r.recording_id: r.table for r in recs}, _manifest(folder)["files"]


def _load(cache: Path) -> list[Recording]:
    descriptor, hydro = MICRO
    return ds.default_dataset(descriptor, hydro, seed=0, minutes=0.1, cache_dir=cache)


def _manifest(folder: Path) -> dict[str, Any]:
    return json.loads((folder / ds.MANIFEST).read_text())


def _assert_rebuilt(built: Built, reason: str) -> None:
    """Loading warns with ``reason`` and gives the original recordings, all of them, and the
    original files."""
    folder, tables, files = built
    with pytest.warns(ds.CacheWarning, match=reason) as caught:
        recs = _load(folder.parent)
    assert len(caught) == 1
    assert "simulating the dataset again" in str(caught[0].message)
    assert [r.recording_id for r in recs] == sorted(tables)
    for rec in recs:
        pd.testing.assert_frame_equal(rec.table, tables[rec.recording_id])
    assert _manifest(folder)["files"] == files
    assert sorted(p.name for p in folder.parent.iterdir()) == [folder.name]


def test_the_manifest_lists_every_file_with_size_rows_and_hash(
    built: Built,
) -> None:
    folder, tables, files = built
    files = {entry["name"]: entry for entry in _manifest(folder)["files"]}
    assert set(files) | {ds.MANIFEST} == {p.name for p in folder.iterdir()}
    for name, entry in files.items():
        data = (folder / name).read_bytes()
        assert entry["bytes"] == len(data)
        assert entry["sha256"] == hashlib.sha256(data).hexdigest()
        if name.endswith(".parquet"):
            assert entry["rows"] == len(tables[name.removesuffix(".parquet")])
        else:
            assert "rows" not in entry
    assert ds.cache_problems(folder, folder.name.split("-")[1]) == []


def test_a_clean_cache_loads_without_warning_or_build(
    built: Built, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder, tables, _ = built
    monkeypatch.setattr(ds, "_build", _no_build)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert [r.recording_id for r in _load(folder.parent)] == sorted(tables)


def _no_build(*args: object, **kwargs: object) -> None:
    raise AssertionError("the cached dataset should have been reused")


def test_a_moved_test_recording_is_rebuilt(built: Built) -> None:
    folder = built[0]
    away = folder.parent.parent / "away"
    away.mkdir()
    for name in ("test-001.parquet", "test-001.json"):
        (folder / name).rename(away / name)
    _assert_rebuilt(built, r"test-001\.parquet is missing; test-001\.json is missing")


def test_a_truncated_table_is_rebuilt(built: Built) -> None:
    folder = built[0]
    table = folder / "train-000.parquet"
    size = table.stat().st_size
    with table.open("r+b") as handle:
        handle.truncate(size // 2)
    _assert_rebuilt(built, rf"train-000\.parquet is truncated \({size // 2} of {size} bytes\)")


def test_one_tampered_byte_is_rebuilt(built: Built) -> None:
    folder = built[0]
    table = folder / "val-000.parquet"
    data = bytearray(table.read_bytes())
    data[len(data) // 2] ^= 0x01
    table.write_bytes(bytes(data))
    _assert_rebuilt(built, r"val-000\.parquet is corrupt \(its SHA-256 differs")


def test_an_extra_recording_is_rebuilt(built: Built) -> None:
    folder = built[0]
    shutil.copy(folder / "test-000.parquet", folder / "test-003.parquet")
    _assert_rebuilt(built, r"test-003\.parquet is not in dataset\.json")


def test_an_unreadable_manifest_is_rebuilt(built: Built) -> None:
    folder = built[0]
    (folder / ds.MANIFEST).write_text('{"files": [')
    _assert_rebuilt(built, r"dataset\.json is unreadable \(JSONDecodeError")


def _strip_hashes(folder: Path) -> dict[str, Any]:
    """Rewrite the manifest as a dadyn without hashes wrote it; the full one is returned."""
    manifest = _manifest(folder)
    old = {k: v for k, v in manifest.items() if k != "files"}
    (folder / ds.MANIFEST).write_text(json.dumps(old, indent=2) + "\n")
    return manifest


def test_an_older_cache_is_given_its_hashes_once(
    built: Built, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder, tables, _ = built
    full = _strip_hashes(folder)
    monkeypatch.setattr(ds, "_build", _no_build)
    with pytest.warns(ds.CacheWarning, match="had no file hashes .* their hashes were added"):
        recs = _load(folder.parent)
    assert [r.recording_id for r in recs] == sorted(tables)
    assert _manifest(folder) == full
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _load(folder.parent)


def test_an_older_cache_with_a_broken_table_is_rebuilt(
    built: Built,
) -> None:
    folder, tables, _ = built
    _strip_hashes(folder)
    (folder / "test-002.parquet").write_bytes(b"PAR1 cut short")
    with pytest.warns(ds.CacheWarning, match=r"test-002\.parquet.*simulating the dataset again"):
        recs = _load(folder.parent)
    assert [r.recording_id for r in recs] == sorted(tables)
    for rec in recs:
        pd.testing.assert_frame_equal(rec.table, tables[rec.recording_id])
    assert "files" in _manifest(folder)


def test_an_older_cache_missing_a_recording_is_rebuilt(
    built: Built,
) -> None:
    folder, tables, _ = built
    _strip_hashes(folder)
    (folder / "test-001.parquet").unlink()
    (folder / "test-001.json").unlink()
    with pytest.warns(ds.CacheWarning, match="not the plan's 5"):
        recs = _load(folder.parent)
    assert [r.recording_id for r in recs] == sorted(tables)


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_stale_scratch_folders_of_dead_builds_are_removed(tmp_path: Path) -> None:
    alive = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        time.sleep(0.05)
        dead = tmp_path / f".ucat-0123456789abcdef.tmp-{_dead_pid()}-0a1b2c3d"
        discarded = tmp_path / f".ucat-0123456789abcdef.stale-{_dead_pid()}-0a1b2c3d"
        live = tmp_path / f".ucat-0123456789abcdef.tmp-{alive.pid}-0a1b2c3d"
        reused = tmp_path / f".microcat-0123456789abcdef.tmp-{alive.pid}-ffffffff"
        mine = tmp_path / f".microcat-0123456789abcdef.tmp-{os.getpid()}-0a1b2c3d"
        other = tmp_path / f".notes.tmp-{_dead_pid()}"
        for folder in (dead, discarded, live, reused, mine, other):
            folder.mkdir()
            (folder / "train-000.parquet").write_bytes(b"partial")
        hour_ago = time.time() - 3600
        os.utime(reused, (hour_ago, hour_ago))
        removed = ds.remove_stale_scratch(tmp_path)
    finally:
        alive.kill()
        alive.wait()
    assert sorted(removed) == sorted([dead, discarded, reused])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in (live, mine, other))


def test_a_build_removes_stale_scratch_folders(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sim_plan, "DEFAULT_SPLITS", sim_plan.SplitMinutes(val=0.1, test=0.1))
    stale = tmp_path / f".microcat-0123456789abcdef.tmp-{_dead_pid()}-0a1b2c3d"
    stale.mkdir()
    _load(tmp_path)
    assert not stale.exists()
    assert [p.name for p in tmp_path.iterdir()] == [
        f"microcat-{ds.dataset_key(*MICRO, minutes=0.1, seed=0)}"
    ]


def test_the_cli_prints_a_cache_warning_as_one_line() -> None:
    from dadyn.cli.errors import ErrorReportingGroup

    demo = typer.Typer(cls=ErrorReportingGroup)

    @demo.callback()
    def root() -> None:
        """A group, as the dadyn CLI is."""

    @demo.command()
    def load() -> None:
        message = "cache c: a.parquet is missing; simulating the dataset again"
        warnings.warn(message, ds.CacheWarning, stacklevel=1)
        warnings.warn("some library's own warning", UserWarning, stacklevel=1)

    with pytest.warns(UserWarning, match="some library's own warning") as caught:
        res = CliRunner().invoke(demo, ["load"])
    assert res.exit_code == 0
    assert res.stderr == ("warning: cache c: a.parquet is missing; simulating the dataset again\n")
    assert [w.category for w in caught] == [UserWarning]


def test_an_older_cache_that_cannot_be_written_is_still_read(
    built: Built, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder, tables, _ = built
    _strip_hashes(folder)

    def read_only(path: Path, *args: object, **kwargs: object) -> Path:
        raise PermissionError(errno.EACCES, "Permission denied", str(path))

    monkeypatch.setattr(atomic, "atomic_write_text", read_only)
    with pytest.warns(ds.CacheWarning, match=r"hashes could not be added \(Permission denied\)"):
        recs = _load(folder.parent)
    assert [r.recording_id for r in recs] == sorted(tables)
    assert "files" not in _manifest(folder)


def test_a_verified_but_unreadable_table_is_an_error_not_a_rebuild(
    built: Built, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = built[0]
    garbage = b"PAR1 not a table PAR1"
    (folder / "test-000.parquet").write_bytes(garbage)
    manifest = _manifest(folder)
    for entry in manifest["files"]:
        if entry["name"] == "test-000.parquet":
            entry.update(bytes=len(garbage), sha256=hashlib.sha256(garbage).hexdigest())
    (folder / ds.MANIFEST).write_text(json.dumps(manifest))
    monkeypatch.setattr(ds, "_build", _no_build)
    with pytest.raises(RecordingError, match=r"test-000\.parquet"):
        _load(folder.parent)
