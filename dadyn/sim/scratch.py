"""The temporary folders of simulated-dataset builds, and the removal of those whose build
process died (:func:`remove_stale_scratch`, called before each build by
:mod:`dadyn.sim.dataset`)."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

SCRATCH = re.compile(r"^\.(?P<name>.+)\.(?:tmp|stale)-(?P<pid>\d+)-[0-9a-f]{8}$")
"""Temporary (``tmp``) and discarded (``stale``) folders of a build, named with its pid."""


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
        match = SCRATCH.match(path.name)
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
