"""The CLI's one error path: dadyn's errors become one ``error: <message>`` line, exit 1.

Every command runs inside :class:`ErrorReportingGroup`, the root command group, so that a
command raises the library's errors (or :class:`CliError` for a flag it cannot use) and never
prints them itself. A failed file operation (``OSError``: permission denied, disk full, a
read-only file system) is one line too, with the path and what to do. Ctrl-C prints where
the command stopped (:class:`Interrupted`) and exits with status 130, as a shell expects.
A warning of dadyn's (``dadyn.sim.dataset.CacheWarning``, ...) is one ``warning: <message>``
line on stderr, a :class:`~dadyn.errors.Notice` (a dataset simulated on first use) one
``note: <message>`` line.
"""

from __future__ import annotations

import errno
import os
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

import typer
from typer.core import TyperGroup
from typer.exceptions import TyperException

from dadyn.errors import DadynError, Notice
from dadyn.paths import cache_home

__all__ = ["CliError", "ErrorReportingGroup", "Interrupted", "is_user_error", "os_error_message"]

INTERRUPTED_EXIT = 130
"""The exit status after Ctrl-C: 128 + SIGINT, as shells report it."""

_OS_FIXES = {
    errno.EACCES: "check its permissions, or use another path",
    errno.EPERM: "check its permissions, or use another path",
    errno.EROFS: "the file system is read-only; use another path",
    errno.ENOSPC: "the disk is full; free some space or use another disk",
    errno.ENOENT: "check the path",
    errno.ENOTDIR: "a part of the path is a file, not a folder; check the path",
    errno.EISDIR: "it is a folder; give a file",
}

_LAZY_ERRORS = (("dadyn.report.saved", "RunFolderError"),)
"""User errors outside :class:`~dadyn.errors.DadynError` (a broken run folder is a
``FileNotFoundError``), of modules the CLI imports only when a command needs them."""

INTERNAL_EXIT = 70
"""The exit status after an error of dadyn itself (a bug): ``EX_SOFTWARE`` of sysexits.h."""

REPORT_AT = "https://github.com/dadyn/dadyn/issues"
"""Where a user reports an internal error."""


class CliError(DadynError):
    """A flag or argument a command cannot use (``--minutes must be positive, got -1``)."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C, with where the command stopped and what it left on disk, e.g.
    ``"interrupted at epoch 3 of 50 (training autoencoder); nothing written"``."""


def os_error_message(exc: OSError) -> str:
    """A failed file operation in one line: the path, the reason and the fix.

    ``"/data/runs/a/results.json: Permission denied; check its permissions, or use another
    path"``; an error that names no file keeps its own words, with the fix where one is known.
    """
    fix = _OS_FIXES.get(exc.errno or 0)
    if exc.filename is None:
        return str(exc) + (f"; {fix}" if fix and exc.errno != errno.ENOENT else "")
    where = str(exc.filename)
    if exc.filename2 is not None:
        where += f" -> {exc.filename2}"
    return f"{where}: {exc.strerror or exc}" + (f"; {fix}" if fix else "")


def is_user_error(exc: BaseException) -> bool:
    """Whether ``exc`` reports bad input or a failed run, rather than a bug in dadyn.

    These are dadyn's errors (:class:`~dadyn.errors.DadynError`, which plugin, compare,
    training and configuration errors derive from), an existing output
    (``FileExistsError``) and a broken run folder. Any other exception, a bare ``ValueError``
    included, is a bug. An error class of a module not imported yet cannot have been raised,
    so such modules are not imported here.
    """
    kinds: list[type[BaseException]] = [DadynError, FileExistsError]
    for module, name in _LAZY_ERRORS:
        loaded = sys.modules.get(module)
        if loaded is not None:
            kinds.append(getattr(loaded, name))
    return isinstance(exc, tuple(kinds))


def save_traceback(exc: BaseException) -> Path | None:
    """Write ``exc``'s traceback to a new file under ``$DADYN_CACHE_DIR/tracebacks`` (else
    ``~/.cache/dadyn/tracebacks``, else the temporary folder); None when none can be
    written."""
    import tempfile
    import traceback
    from datetime import UTC, datetime

    text = "".join(traceback.format_exception(exc))
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%S")
    name = f"traceback-{stamp}-{os.getpid()}.txt"
    for folder in (cache_home() / "tracebacks", Path(tempfile.gettempdir())):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / name
            path.write_text(f"dadyn {_version()}\n{' '.join(sys.argv)}\n\n{text}", "utf-8")
        except OSError:
            continue
        return path
    return None


def internal_error_message(exc: BaseException) -> str:
    """A bug in one line: what was raised, where its traceback was saved, where to report it."""
    what = f"{type(exc).__name__}: {exc}".rstrip(": ")
    path = save_traceback(exc)
    saved = f"the traceback is in {path}" if path else "the traceback could not be saved"
    return (
        f"internal error ({what.splitlines()[0] if what else type(exc).__name__}); this is a "
        f"bug in dadyn or a plugin, not in your input: {saved}; please report it with that "
        f"file at {REPORT_AT}"
    )


def _version() -> str:
    from dadyn import __version__

    return __version__


def _one_line_warnings(previous: Callable[..., None]) -> Callable[..., None]:
    """A ``warnings.showwarning`` printing a warning of a dadyn class as one ``warning: ...``
    line on stderr, and handing every other warning to ``previous``."""

    def show(
        message: Warning | str,
        category: type[Warning],
        filename: str,
        lineno: int,
        file: TextIO | None = None,
        line: str | None = None,
    ) -> None:
        if issubclass(category, Notice):
            typer.echo(f"note: {message}", err=True)
        elif category.__module__.split(".")[0] == "dadyn":
            typer.echo(f"warning: {message}", err=True)
        else:
            previous(message, category, filename, lineno, file, line)

    return show


class ErrorReportingGroup(TyperGroup):
    """The root command group: prints a dadyn error or a failed file operation as
    ``error: <message>`` on stderr and exits with status 1, without a traceback; usage errors
    keep click's exit status 2; Ctrl-C prints where it stopped and exits with 130."""

    def invoke(self, ctx: typer.Context) -> Any:
        try:
            with warnings.catch_warnings():
                warnings.showwarning = _one_line_warnings(warnings.showwarning)
                return super().invoke(ctx)
        except KeyboardInterrupt as exc:
            typer.echo(str(exc) if isinstance(exc, Interrupted) else "interrupted", err=True)
            raise typer.Exit(INTERRUPTED_EXIT) from None
        except (typer.Exit, typer.Abort, TyperException):
            raise
        except Exception as exc:
            if isinstance(exc, OSError):
                message = os_error_message(exc)
            elif is_user_error(exc):
                message = str(exc)
            else:
                typer.echo(f"error: {internal_error_message(exc)}", err=True)
                raise typer.Exit(INTERNAL_EXIT) from None
            typer.echo(f"error: {message}", err=True)
            raise typer.Exit(1) from None
