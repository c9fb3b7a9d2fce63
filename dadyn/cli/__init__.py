"""The ``dadyn`` command line: a thin Typer layer over the library.

One module per concern: :mod:`~dadyn.cli.plugins`, :mod:`~dadyn.cli.robots`,
:mod:`~dadyn.cli.recordings`, :mod:`~dadyn.cli.simulate`, :mod:`~dadyn.cli.run`,
:mod:`~dadyn.cli.compare`, :mod:`~dadyn.cli.report`, :mod:`~dadyn.cli.imports`,
:mod:`~dadyn.cli.export` and :mod:`~dadyn.cli.estimate`; the options ``run``,
``compare`` and ``curve`` share are in :mod:`~dadyn.cli.options`; every command's errors
reach the terminal through :mod:`~dadyn.cli.errors`.
"""

from __future__ import annotations

from typing import Annotated

import typer

from dadyn.cli.compare import compare
from dadyn.cli.console import start_command
from dadyn.cli.curve import curve
from dadyn.cli.errors import ErrorReportingGroup
from dadyn.cli.estimate import estimate
from dadyn.cli.export import export
from dadyn.cli.imports import import_app
from dadyn.cli.options import ConfigFlagsCommand
from dadyn.cli.plugins import plugins_app
from dadyn.cli.recordings import recordings_app
from dadyn.cli.report import report
from dadyn.cli.robots import robots_app
from dadyn.cli.run import run
from dadyn.cli.simulate import simulate

__all__ = ["app", "main"]

app = typer.Typer(
    name="dadyn",
    help="Transfer learned dynamics models between morphologically similar robots.",
    no_args_is_help=True,
    add_completion=False,
    cls=ErrorReportingGroup,
)
app.add_typer(plugins_app, name="plugins")
app.add_typer(robots_app, name="robots")
app.add_typer(recordings_app, name="recordings")
app.command("simulate")(simulate)
app.command("run", cls=ConfigFlagsCommand)(run)
app.command("report")(report)
app.command("compare", cls=ConfigFlagsCommand)(compare)
app.command("curve", cls=ConfigFlagsCommand)(curve)
app.add_typer(import_app, name="import")
app.command("export")(export)
app.command("estimate")(estimate)


def _version(value: bool) -> None:
    if value:
        from dadyn import __version__

        typer.echo(f"dadyn {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """dadyn: domain-adapted dynamics for robot siblings."""
    start_command()


def main() -> None:
    """Entry point of the ``dadyn`` console script."""
    app()
