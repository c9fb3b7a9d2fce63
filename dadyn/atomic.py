"""Atomic file writes that never clobber an existing file by accident.

A writer writes to a temporary file in the target's own directory (so the final rename stays on
one file system), the data are flushed to disk with ``fsync``, and only then does the temporary
file take the target's name. Readers see either the old file or the complete new one, never a
partial write. Without ``force`` an existing target is never replaced: the final step links the
temporary file to the target name, which fails if another writer got there first.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = [
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "exists_error",
]


def _current_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_NEW_FILE_MODE = 0o666 & ~_current_umask()


def exists_error(*paths: Path | str) -> FileExistsError:
    """The error for targets that exist and may only be replaced with ``--force``.

    Parameters
    ----------
    *paths
        The existing targets (at least one).

    Returns
    -------
    FileExistsError
        With a message like ``"runs/a.csv already exists; pass --force to overwrite"``.
    """
    if not paths:
        raise ValueError("exists_error needs at least one path")
    names = [str(p) for p in paths]
    if len(names) == 1:
        return FileExistsError(f"{names[0]} already exists; pass --force to overwrite")
    listed = ", ".join(names[:-1]) + f" and {names[-1]}"
    return FileExistsError(f"{listed} already exist; pass --force to overwrite")


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(directory: Path) -> None:
    if os.name != "posix":
        return
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _publish(tmp: Path, target: Path, *, force: bool) -> None:
    if force:
        os.replace(tmp, target)
        return
    try:
        os.link(tmp, target)
    except FileExistsError:
        raise exists_error(target) from None
    except OSError:
        if target.exists():
            raise exists_error(target) from None
        os.replace(tmp, target)
    else:
        tmp.unlink()


@contextlib.contextmanager
def atomic_path(path: Path | str, *, force: bool = False) -> Iterator[Path]:
    """Give a temporary path to write to; it becomes ``path`` when the block succeeds.

    The temporary file lies beside ``path``, is hidden (its name starts with a dot) and keeps
    the target's suffix, so writers that infer a format from the suffix (pandas) still do.
    It exists (empty) when the block starts; writers may replace it.

    Parameters
    ----------
    path
        The target file; its directory must exist.
    force
        Replace ``path`` if it exists. Without it an existing ``path`` raises
        :class:`FileExistsError`, both before the block runs and at the final rename.

    Yields
    ------
    Path
        The temporary file to write to. On success it is fsynced and renamed to ``path``; on
        an exception it is deleted and the exception propagates.

    Raises
    ------
    FileExistsError
        ``path`` exists and ``force`` is false: ``"<path> already exists; pass --force to
        overwrite"``.
    FileNotFoundError
        The directory of ``path`` does not exist.
    """
    target = Path(path)
    if not force and target.exists():
        raise exists_error(target)
    directory = target.parent
    if not directory.is_dir():
        raise FileNotFoundError(f"directory {directory} does not exist (writing {target})")
    fd, name = tempfile.mkstemp(
        dir=directory, prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}"
    )
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"the writer removed the temporary file {tmp}")
        keep_mode = force and target.exists()
        os.chmod(tmp, target.stat().st_mode & 0o7777 if keep_mode else _NEW_FILE_MODE)
        _fsync_file(tmp)
        _publish(tmp, target, force=force)
        _fsync_dir(directory)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_bytes(path: Path | str, data: bytes, *, force: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically.

    Parameters
    ----------
    path
        The target file; its directory must exist.
    data
        The file's full content.
    force
        Replace ``path`` if it exists (else :class:`FileExistsError`).

    Returns
    -------
    Path
        ``path``.
    """
    target = Path(path)
    with atomic_path(target, force=force) as tmp:
        tmp.write_bytes(data)
    return target


def atomic_write_text(
    path: Path | str, text: str, *, force: bool = False, encoding: str = "utf-8"
) -> Path:
    """Write ``text`` to ``path`` atomically, encoded with ``encoding``, newlines as given.

    ``path``, ``force`` and the return value are those of :func:`atomic_write_bytes`.
    """
    return atomic_write_bytes(path, text.encode(encoding), force=force)
