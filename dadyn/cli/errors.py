"""The CLI's one error path: dadyn's errors become one ``error: <message>`` line, exit 1.

Every command runs inside :class:`ErrorReportingGroup`, the root command group, so that a
command raises the library's errors (or :class:`CliError` for a flag it cannot use) and never
prints them itself. A failed file operation (``OSError``: permission denied, disk full, a
read-only file system) is one line too, with the path and what to do. Ctrl-C prints where
the command stopped (:class:`Interrupted`) and exits with status 130, as a shell expects.
A warning of dadyn's (``dadyn.sim.dataset.CacheWarning``, ...) is one ``warning: <message>``
line on stderr.
"""

from __future__ import annotations

import errno
import sys
import warnings
from collections.abc import Callable
from typing import Any, TextIO

import typer
from typer.core import TyperGroup

from dadyn.errors import DadynError
from dadyn.registry import PluginError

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

_LAZY_ERRORS = (
    ("dadyn.train", "TrainingDivergedError"),
    ("dadyn.report.saved", "RunFolderError"),
)
"""Errors of modules the CLI imports only when a command needs them."""


class CliError(DadynError):
    """A flag or argument a command cannot use (``--minutes must be positive, got -1``)."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C, with where the command stopped and what it left on disk, e.g.
    ``"interrupted at epoch 3 of 50 (training autoencoder); nothing written"``."""


def os_error_message(exc: OSError) -> str:
    """A failed file operation in one line: the path, the reason and the fix.

    ``"/data/runs/a/results.json: Permission denied; check its permissions, or use another
    path"``; an error that names no file keeps its own words.
    """
    if exc.filename is None:
        return str(exc)
    fix = _OS_FIXES.get(exc.errno or 0)
    where = str(exc.filename)
    if exc.filename2 is not None:
        where += f" -> {exc.filename2}"
    return f"{where}: {exc.strerror or exc}" + (f"; {fix}" if fix else "")


def is_user_error(exc: BaseException) -> bool:
    """Whether ``exc`` reports bad input or a failed run, rather than a bug in dadyn.

    These are dadyn's errors (:class:`~dadyn.errors.DadynError`, :class:`PluginError`, every
    ``ValueError`` the library raises for a bad value), a diverged training, an existing run
    folder or recording (``FileExistsError``) and a broken run folder. An error class of a
    module not imported yet cannot have been raised, so such modules are not imported here.
    """
    kinds: list[type[BaseException]] = [DadynError, PluginError, ValueError, FileExistsError]
    for module, name in _LAZY_ERRORS:
        loaded = sys.modules.get(module)
        if loaded is not None:
            kinds.append(getattr(loaded, name))
    return isinstance(exc, tuple(kinds))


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
        if category.__module__.split(".")[0] == "dadyn":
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
        except Exception as exc:
            if isinstance(exc, OSError):
                message = os_error_message(exc)
            elif is_user_error(exc):
                message = str(exc)
            else:
                raise
            typer.echo(f"error: {message}", err=True)
            raise typer.Exit(1) from None
