"""The CLI's one error path: dadyn's errors become one ``error: <message>`` line, exit 1.

Every command runs inside :class:`ErrorReportingGroup`, the root command group, so that a
command raises the library's errors (or :class:`CliError` for a flag it cannot use) and never
prints them itself.
"""

from __future__ import annotations

import sys
from typing import Any

import typer
from typer.core import TyperGroup

from dadyn.errors import DadynError
from dadyn.registry import PluginError

__all__ = ["CliError", "ErrorReportingGroup", "is_user_error"]

_LAZY_ERRORS = (
    ("dadyn.train", "TrainingDivergedError"),
    ("dadyn.report.saved", "RunFolderError"),
)
"""Errors of modules the CLI imports only when a command needs them."""


class CliError(DadynError):
    """A flag or argument a command cannot use (``--minutes must be positive, got -1``)."""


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


class ErrorReportingGroup(TyperGroup):
    """The root command group: prints a dadyn error as ``error: <message>`` on stderr and
    exits with status 1, without a traceback; usage errors keep click's exit status 2."""

    def invoke(self, ctx: typer.Context) -> Any:
        try:
            return super().invoke(ctx)
        except Exception as exc:
            if not is_user_error(exc):
                raise
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(1) from None
