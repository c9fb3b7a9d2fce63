"""Atomic file writes that never clobber an existing file by accident, and output folders
checked and locked before a command spends any time on them.

A writer writes to a temporary file in the target's own directory (so the final rename stays on
one file system), the data are flushed to disk with ``fsync``, and only then does the temporary
file take the target's name. Readers see either the old file or the complete new one, never a
partial write. Without ``force`` an existing target is never replaced: the final step links the
temporary file to the target name, which fails if another writer got there first.

:func:`output_lock` checks an output folder (a folder, not a file; writable) and holds a lock
file in it, :data:`LOCK_FILE`, holding the process id, for as long as a command writes there:
a second dadyn process on the same folder is refused at once, with the first one's pid, rather
than failing at its last write after a whole training.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from dadyn.errors import DadynError

__all__ = [
    "LOCK_FILE",
    "OutputFolderError",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "exists_error",
    "file_problem",
    "output_lock",
]

LOCK_FILE = ".dadyn.lock"
"""The lock file a command holds in its output folder: the process id, one line."""


class OutputFolderError(DadynError):
    """An output folder that is a file, cannot be written, or is in use by another process."""


def _current_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_NEW_FILE_MODE = 0o666 & ~_current_umask()


def file_problem(path: Path | str, what: str = "file") -> str | None:
    """Why ``path`` cannot be read as a ``what`` (a recording, a sidecar), or ``None``.

    A missing path, a folder, and anything that is not a regular file (a FIFO, which would
    block the reader forever; a socket; a device) each get their own words and fix, checked
    with ``stat`` before anything opens the path.
    """
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "file not found"
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc}); check the path and its permissions"
    if stat.S_ISDIR(mode):
        return f"is a directory, not a file; give the {what} itself"
    if not stat.S_ISREG(mode):
        return f"is not a regular file (a pipe, socket or device); give the {what} as a file"
    if not os.access(path, os.R_OK):
        return "cannot be read (Permission denied); check its permissions"
    return None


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


def _named(exc: OSError, target: Path, tmp: Path) -> OSError:
    """``exc`` naming ``target``, where it names no file or the temporary one (a write that
    fails for a full disk names nothing), so that the user reads which output failed."""
    if isinstance(exc, FileExistsError) or exc.errno is None:
        return exc
    if exc.filename is not None and Path(exc.filename) != tmp:
        return exc
    return type(exc)(exc.errno, exc.strerror or str(exc), str(target))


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
    try:
        fd, name = tempfile.mkstemp(
            dir=directory, prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}"
        )
    except OSError as exc:
        raise _named(exc, target, Path(exc.filename or target)) from exc
    os.close(fd)
    tmp = Path(name)
    try:
        try:
            yield tmp
            if not tmp.exists():
                raise FileNotFoundError(f"the writer removed the temporary file {tmp}")
            keep_mode = force and target.exists()
            os.chmod(tmp, target.stat().st_mode & 0o7777 if keep_mode else _NEW_FILE_MODE)
            _fsync_file(tmp)
            _publish(tmp, target, force=force)
            _fsync_dir(directory)
        except OSError as exc:
            raise _named(exc, target, tmp) from exc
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


def _lock_holder(lock: Path) -> int | None:
    """The live process that holds ``lock``, or ``None`` for a stale or unreadable lock."""
    try:
        pid = int(lock.read_text(encoding="ascii").strip())
    except (OSError, ValueError):
        return None
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        return pid
    return pid


def _unwritable(path: Path, exc: OSError, what: str) -> OutputFolderError:
    return OutputFolderError(
        f"cannot write in {path} ({exc.strerror or exc}); make it writable or use another "
        f"folder for {what}"
    )


def _make_folder(path: Path, what: str) -> bool:
    """Create ``path`` (and its parents); whether it was created. Refuses a file."""
    if path.is_dir():
        return False
    file = next((p for p in (path, *path.parents) if p.exists() and not p.is_dir()), None)
    if file is not None:
        raise OutputFolderError(f"{file} is a file, not a folder; use a folder for {what}")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputFolderError(
            f"cannot create {path} ({exc.strerror or exc}); use a folder you can write to "
            f"for {what}"
        ) from exc
    return True


def _take_lock(lock: Path, what: str) -> None:
    """Create ``lock`` holding this process's id; refuse when a live process holds it."""
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            pid = _lock_holder(lock)
            if pid is not None:
                raise OutputFolderError(
                    f"{lock.parent} is in use by another dadyn process (pid {pid}); wait for "
                    f"it to finish or use another folder for {what} (if pid {pid} is no "
                    f"dadyn process, remove {lock})"
                ) from None
            lock.unlink(missing_ok=True)
            continue
        except OSError as exc:
            raise _unwritable(lock.parent, exc, what) from exc
        with os.fdopen(fd, "w", encoding="ascii") as handle:
            handle.write(f"{os.getpid()}\n")
        return
    raise OutputFolderError(f"{lock.parent}: another process keeps taking {lock}; retry")


@contextlib.contextmanager
def output_lock(path: Path | str, *, what: str = "--out") -> Iterator[Path]:
    """Check the output folder ``path`` and hold its lock file while the block runs.

    The folder is created when missing (and removed again when the block leaves it empty);
    a file in its place, a folder that cannot be written, or a lock held by a live process
    is refused before the block runs. A lock left by a process that died is taken over.

    Parameters
    ----------
    path
        The output folder.
    what
        How the user names the folder (``"--out"``, ``"RUN_DIR"``), for the messages.

    Yields
    ------
    Path
        The folder.

    Raises
    ------
    OutputFolderError
        ``"runs/a is in use by another dadyn process (pid 4242); ..."``, ``"runs/a is a
        file, not a folder; ..."`` or ``"cannot write in runs/a (Permission denied); ..."``.
    """
    folder = Path(path)
    created = _make_folder(folder, what)
    lock = folder / LOCK_FILE
    _take_lock(lock, what)
    try:
        yield folder
    finally:
        if _lock_holder(lock) == os.getpid():
            lock.unlink(missing_ok=True)
        if created:
            with contextlib.suppress(OSError):
                folder.rmdir()
