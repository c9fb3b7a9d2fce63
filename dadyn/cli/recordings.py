"""``dadyn recordings validate PATH... [--robot REF]``: check canonical recordings;
``dadyn recordings path ROBOT [--split S] [--index I]``: where a simulated robot's are."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dadyn.cli.console import console
from dadyn.cli.errors import CliError
from dadyn.cli.robots import ROBOT_REF_HELP

if TYPE_CHECKING:
    from dadyn.data.recording import Recording
    from dadyn.robot import RobotDescriptor

recordings_app = typer.Typer(
    help="Check canonical recordings; print where a simulated robot's are.", no_args_is_help=True
)


class SplitChoice(StrEnum):
    train = "train"
    val = "val"
    test = "test"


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
    from dadyn.registry import PluginError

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


def _cache_folder(root: Path, recordings: list[Recording]) -> Path:
    """The complete cache folder under ``root`` whose sidecars are these recordings' metadata:
    the folder the robot read them from (found by content, not by recomputing its key)."""
    import glob

    from dadyn.data.recording import RecordingMeta
    from dadyn.errors import DadynError
    from dadyn.sim.dataset import MANIFEST

    metas = {r.recording_id: r.meta for r in recordings}
    name = recordings[0].meta.robot
    for folder in sorted(root.glob(f"{glob.escape(name)}-*")):
        if not (folder / MANIFEST).is_file():
            continue
        sidecars = [folder / f"{rid}.json" for rid in metas]
        if all(p.is_file() for p in sidecars) and all(
            RecordingMeta.model_validate_json(p.read_text(encoding="utf-8")) == metas[p.stem]
            for p in sidecars
        ):
            return folder
    raise DadynError(
        f"{root}: no cached dataset of robot {name!r} holds the recordings it read; "
        "is another process rewriting the cache? run the command again"
    )


def _chosen(
    recordings: list[Recording], split: SplitChoice | None, index: int | None, robot: str
) -> list[Recording]:
    """The recordings of ``split`` (all when ``None``), sorted by id; only the ``index``-th
    when given."""
    picked = sorted(
        (r for r in recordings if split is None or r.meta.split == split.value),
        key=lambda r: r.recording_id,
    )
    what = f"{split.value} recording(s)" if split is not None else "recording(s)"
    if not picked:
        raise CliError(f"--split {split}: robot {robot!r} has no {what}")
    if index is None:
        return picked
    if not 0 <= index < len(picked):
        ids = ", ".join(r.recording_id for r in picked)
        raise CliError(
            f"--index {index}: robot {robot!r} has {len(picked)} {what} ({ids}); "
            f"give 0 to {len(picked) - 1}"
        )
    return [picked[index]]


@recordings_app.command("path")
def recordings_path(
    robot: Annotated[str, typer.Argument(help="A simulated robot plugin (ucat, microcat).")],
    split: Annotated[
        SplitChoice | None, typer.Option(help="Only the recordings of this split.")
    ] = None,
    index: Annotated[
        int | None,
        typer.Option(help="Only the recording at this position (0, 1, ...) of those, by id."),
    ] = None,
    override: Annotated[
        list[str] | None,
        typer.Option(
            "-o",
            "--override",
            help="A robot parameter as key=value, as in dadyn run's -o target.params.KEY "
            "(seed, minutes, labels, ...: dadyn plugins show ROBOT).",
        ),
    ] = None,
) -> None:
    """Print the paths of a simulated robot's cached recordings, one a line (in
    $DADYN_CACHE_DIR/sim, else ~/.cache/dadyn/sim, or cache_dir), simulating its dataset on
    first use (a note on stderr says so), for a shell to pass on."""
    from dadyn.config_file import apply_overrides
    from dadyn.folder_robot import is_robot_path
    from dadyn.sim.dataset import cache_root
    from dadyn.sim.robot import simulated_robot

    if is_robot_path(robot):
        raise CliError(
            f"{robot}: a robot folder; its recordings are the .parquet and .csv files there "
            "(dadyn recordings path takes a simulated robot plugin: ucat, microcat)"
        )
    try:
        plugin = simulated_robot(robot, apply_overrides({}, list(override or [])))
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if plugin.config.data_dir is not None:
        raise CliError(
            f"robot {robot!r} reads its recordings from data_dir={str(plugin.config.data_dir)!r}: "
            "they are the .parquet and .csv files there"
        )
    cache = plugin.config.cache_dir
    root = Path(cache).expanduser() if cache is not None else cache_root()
    recordings = plugin.recordings()
    folder = _cache_folder(root, recordings)
    for rec in _chosen(recordings, split, index, robot):
        typer.echo(str(folder / f"{rec.recording_id}.parquet"))
