"""``dadyn recordings validate PATH... [--robot REF]``: check canonical recordings."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dadyn.cli.console import console
from dadyn.cli.errors import CliError
from dadyn.cli.robots import ROBOT_REF_HELP
from dadyn.registry import PluginError

if TYPE_CHECKING:
    from dadyn.robot import RobotDescriptor

recordings_app = typer.Typer(help="Check canonical recordings.", no_args_is_help=True)


def _recording_files(paths: list[Path]) -> list[Path]:
    """The files named, and the recording tables of the folders named."""
    from dadyn.data.io import TABLE_SUFFIXES

    files: list[Path] = []
    for p in paths:
        if p.is_dir():
            found = sorted(
                f
                for f in p.iterdir()
                if f.suffix.lower() in TABLE_SUFFIXES and not f.name.startswith(".")
            )
            if not found:
                raise CliError(f"{p}: folder holds no .csv or .parquet recording")
            files += found
        elif p.exists():
            files.append(p)
        else:
            raise CliError(f"{p}: no such file or folder")
    return files


def _sidecar_descriptor(name: str) -> RobotDescriptor | None:
    """The descriptor of the robot a sidecar names, or ``None`` (with a note) if none is."""
    from dadyn.folder_robot import resolve_robot

    try:
        return resolve_robot(name).descriptor()
    except PluginError:
        typer.echo(
            f"note: robot {name!r} is not installed; fin count and sample rate "
            "are not checked against a descriptor",
            err=True,
        )
        return None


def _folder_descriptor(
    f: Path, folders: dict[Path, tuple[RobotDescriptor, str] | None]
) -> tuple[RobotDescriptor, str] | None:
    """The descriptor of the robot folder that holds ``f`` (and its ``robot.toml``), if any."""
    from dadyn.folder_robot import ROBOT_FILE, folder_robot

    parent = f.parent
    if parent not in folders:
        robot = folder_robot(parent)
        folders[parent] = None if robot is None else (robot.descriptor(), str(parent / ROBOT_FILE))
    return folders[parent]


@recordings_app.command("validate")
def recordings_validate(
    paths: Annotated[list[Path], typer.Argument(help="Recording files or folders of them.")],
    robot: Annotated[
        str | None,
        typer.Option(
            help="Check against this robot (default: the folder's robot.toml, else the "
            "sidecar's). " + ROBOT_REF_HELP
        ),
    ] = None,
) -> None:
    """Validate canonical recordings (CSV or Parquet with a JSON sidecar); exit 1 on errors.

    Range checks (:mod:`dadyn.data.ranges`) print their warnings and pass."""
    from dadyn.data.io import read_recording
    from dadyn.data.validate import RecordingError
    from dadyn.errors import Issue
    from dadyn.folder_robot import resolve_robot

    files = _recording_files(paths)
    descriptors: dict[str, RobotDescriptor | None] = {}
    folders: dict[Path, tuple[RobotDescriptor, str] | None] = {}
    if robot:
        descriptors[robot] = resolve_robot(robot).descriptor()
    bad = 0
    for f in files:
        warnings: list[Issue] = []
        try:
            found = None if robot else _folder_descriptor(f, folders)
            if found is not None:
                descriptor, where = found
                name = descriptor.name
            else:
                name = robot or read_recording(f, validate=False).meta.robot
                if name not in descriptors:
                    descriptors[name] = _sidecar_descriptor(name)
                descriptor, where = descriptors[name], None
            rec = read_recording(f, descriptor=descriptor, warnings=warnings, robot_source=where)
        except RecordingError as exc:
            bad += 1
            typer.echo(f"FAIL {exc}", err=True)
        else:
            console.print(
                f"[green]ok[/]   {f} ({len(rec.table)} rows, {rec.duration:.1f} s, robot {name})",
                soft_wrap=True,
            )
        for w in warnings:
            typer.echo(f"warning: {w}", err=True)
    if bad:
        raise CliError(f"{bad} of {len(files)} recording(s) failed validation")
