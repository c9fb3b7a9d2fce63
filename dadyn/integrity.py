"""What a folder's completion marker vouches for, and the check that it still holds.

A run folder, and each cell of ``dadyn compare`` and ``dadyn curve``, ends with
:data:`COMPLETE_FILE` (``RunFolder.COMPLETE``, :mod:`dadyn.run_folder`): the files written,
and the SHA-256 of each one its results are read back from. A reader that would reuse the
folder (a rerun skipping a finished cell, the tables gathered after the last cell) calls
:func:`marker_problem` first: a file edited, truncated, made unreadable or removed since it
was written makes the folder unfinished, and it is written again rather than read.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections.abc import Iterable
from datetime import UTC, datetime
from pathlib import Path

from dadyn.atomic import atomic_write_text

__all__ = [
    "COMPLETE_FILE",
    "CellChangedWarning",
    "marker_problem",
    "sha256_file",
    "warn_changed",
    "write_marker",
]

COMPLETE_FILE = "complete.json"
"""The completion marker, written after every other file of the folder: the files written, the
SHA-256 of those it vouches for, and when."""


class CellChangedWarning(UserWarning):
    """A finished cell whose files changed or vanished: it runs again."""


def sha256_file(path: Path) -> str:
    """The SHA-256 of ``path``'s bytes (hex), read in chunks: a model file may be large."""
    with path.open("rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def _listed(folder: Path) -> list[str]:
    return sorted(
        p.relative_to(folder).as_posix()
        for p in folder.rglob("*")
        if p.is_file() and not p.name.startswith(".") and p.name != COMPLETE_FILE
    )


def write_marker(folder: Path, unhashed: Iterable[str] = ()) -> Path:
    """Write :data:`COMPLETE_FILE` into ``folder``: every file in it (hidden ones aside), and
    the SHA-256 of each except those under the names or folders ``unhashed`` (what is
    re-rendered from the others, such as plots)."""
    skip = tuple(unhashed)
    files = _listed(folder)
    hashes = {
        f: sha256_file(folder / f)
        for f in files
        if not any(f == s or f.startswith(f"{s}/") for s in skip)
    }
    done = {
        "files": files,
        "sha256": hashes,
        "completed": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    return atomic_write_text(folder / COMPLETE_FILE, json.dumps(done, indent=2) + "\n", force=True)


def marker_problem(folder: Path, required: Iterable[str] = ()) -> str | None:
    """Why ``folder`` is not a complete folder whose files are those its marker vouches for
    (``required`` among them), each there, readable and unchanged, in words; None when it
    is."""
    if not folder.is_dir():
        return f"{folder} is missing"
    marker = folder / COMPLETE_FILE
    if not marker.is_file():
        return f"{folder} has no {COMPLETE_FILE}"
    try:
        hashes = json.loads(marker.read_text(encoding="utf-8")).get("sha256")
    except (OSError, UnicodeDecodeError, ValueError, AttributeError):
        return f"{marker} cannot be read"
    if not isinstance(hashes, dict) or not hashes:
        return f"{marker} holds no hashes (written by an older dadyn)"
    for name in required:
        if name not in hashes:
            return f"{marker} does not vouch for {name}"
    for name, digest in hashes.items():
        path = folder / str(name)
        if not path.is_file():
            return f"{path} is missing"
        try:
            changed = sha256_file(path) != digest
        except OSError as exc:
            return f"{path} cannot be read ({exc.strerror or exc})"
        if changed:
            return f"{path} changed since it was written"
    return None


def warn_changed(key: str, problem: str) -> None:
    """Say, as one :class:`CellChangedWarning`, that cell ``key`` runs again and why."""
    warnings.warn(
        CellChangedWarning(f"cell {key} runs again: {problem}"),
        stacklevel=3,
    )
