"""``dadyn import FORMAT INPUT --mapping MAP.toml --out DIR``: lab logs → canonical recordings,
one command per installed input format (the ``formats`` plugin group, built when the command is
asked for), with the import report printed as a table on a wide console and as a compact
summary on a narrow one or a pipe."""

# No ``from __future__ import annotations``: each command's INPUT argument is built from its
# format's class, so typer must see the annotation as an object, not as a string.

from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from typer.core import TyperGroup

from dadyn.cli.console import console

if TYPE_CHECKING:
    from rich.table import Table
    from typer._click import Command

    from dadyn.importers.format import InputFormat
    from dadyn.importers.report import ColumnReport, ImportReport


class FormatGroup(TyperGroup):
    """``dadyn import``: a command for each installed input format, looked up in the
    ``formats`` registry when asked for, so that ``dadyn --help`` imports no format.

    A format whose plugin fails to load is still listed; running it prints the plugin's
    error (``dadyn plugins doctor`` checks every plugin).
    """

    def list_commands(self, ctx: Any) -> list[str]:
        from dadyn.registry import registry

        return [*super().list_commands(ctx), *registry("formats").names()]

    def get_command(self, ctx: Any, cmd_name: str) -> Any:
        from dadyn.registry import PluginError, PluginLoadError, registry

        command = super().get_command(ctx, cmd_name)
        if command is not None or cmd_name not in registry("formats").names():
            return command
        try:
            command = format_command(cmd_name, registry("formats").load(cmd_name))
        except PluginError as exc:
            command = _broken_command(cmd_name, exc)
        except (AttributeError, TypeError) as exc:
            broken = PluginLoadError(
                f"formats plugin {cmd_name!r} is broken: {exc}; dadyn.testing.check_format "
                "lists what a format declares"
            )
            command = _broken_command(cmd_name, broken)
        self.add_command(command, cmd_name)
        return command


import_app = typer.Typer(
    help="Import lab logs (CSV, Parquet, ROS 1/2 bags, MCAP files, a plugin's format) as "
    "canonical recordings.",
    no_args_is_help=True,
    cls=FormatGroup,
)

_COMPACT_COUNTS = ("in", "missing", "filled", "NaN out")
_UNLIMITED = 10_000


class SplitChoice(StrEnum):
    train = "train"
    val = "val"
    test = "test"


class TableChoice(StrEnum):
    parquet = "parquet"
    csv = "csv"


class LabelChoice(StrEnum):
    poses = "poses"
    fused = "fused"


def _title(report: "ImportReport") -> str:
    return (
        f"{report.recording_id}: {report.rows_in} rows in, {report.rows_out} rows out at "
        f"{report.sample_rate:g} Hz"
    )


def report_table(report: "ImportReport") -> "Table":
    """The import report as a rich table: one row per canonical column, every count."""
    from rich.table import Table

    table = Table(title=escape(_title(report)))
    for col in ("column", "source", "kind", "rate in [Hz]"):
        table.add_column(col)
    for col in ("in", "missing", "dropped", "exact", "interpolated", "filled", "NaN out"):
        table.add_column(col, justify="right")
    for c in report.columns:
        table.add_row(
            c.column,
            escape(c.source),
            c.kind,
            "" if c.rate_in is None else f"{c.rate_in:.4g}",
            str(c.samples_in),
            str(c.missing_in),
            str(c.dropped),
            str(c.exact),
            str(c.interpolated),
            str(c.filled),
            str(c.nan_out),
        )
    return table


def _compact_line(cells: tuple[str, ...], source: str, width: int) -> str:
    column, kind, *counts = cells
    head = f"{column:<12} {kind:<8}" + "".join(f" {n:>7}" for n in counts) + "  "
    room = width - len(head)
    if len(source) > room:
        source = source[: max(room - 1, 0)] + "…"
    return (head + source).rstrip()


def report_lines(report: "ImportReport", width: int) -> list[str]:
    """The import report in lines of at most ``width`` characters: per column its kind, the
    samples in, missing in, filled and NaN out, and its source (cut to fit); the other counts
    are in ``<id>.import.json``."""

    def cells(c: "ColumnReport") -> tuple[str, ...]:
        counts = (c.samples_in, c.missing_in, c.filled, c.nan_out)
        return (c.column, c.kind, *map(str, counts))

    lines = [_title(report)[:width]]
    lines.append(_compact_line(("column", "kind", *_COMPACT_COUNTS), "source", width))
    lines += [_compact_line(cells(c), c.source, width) for c in report.columns]
    return lines


def print_report(report: "ImportReport", out: Console) -> None:
    """The full table where it fits the console's width, else the compact lines."""
    from rich.measure import Measurement

    table = report_table(report)
    natural = Measurement.get(out, out.options.update_width(_UNLIMITED), table).maximum
    if natural <= out.width:
        out.print(table)
        return
    for line in report_lines(report, out.width):
        out.print(line, markup=False, highlight=False, soft_wrap=True)


def _run(
    kind: str,
    source: Path,
    mapping: Path,
    out: Path,
    robot: str | None,
    recording_id: str | None,
    split: SplitChoice | None,
    force: bool,
    table_format: TableChoice,
    labels: LabelChoice | None = None,
) -> None:
    from dadyn.atomic import output_lock
    from dadyn.importers import import_log

    with output_lock(out):
        result = import_log(
            kind,
            source,
            mapping,
            out,
            robot=robot,
            recording_id=recording_id,
            split=split.value if split else None,  # type: ignore[arg-type]
            force=force,
            table_format=table_format.value,  # type: ignore[arg-type]
            labels=labels.value if labels else None,  # type: ignore[arg-type]
        )
    report = result.report
    print_report(report, console)
    if report.dropped_rows:
        rows = ", ".join(f"{n} {why}" for why, n in report.dropped_rows.items())
        console.print(f"rows dropped: {rows}", soft_wrap=True)
    for warning in report.warnings:
        typer.echo(f"warning: {warning}", err=True)
    console.print(
        f"wrote {escape(str(result.path))} (robot {escape(report.robot)}, split "
        f"{report.split or 'none'}) and {escape(str(result.report_path))}",
        soft_wrap=True,
    )


MappingOpt = Annotated[Path, typer.Option("--mapping", help="The mapping (TOML).")]
OutOpt = Annotated[Path, typer.Option("--out", help="Folder for the recording.")]
RobotOpt = Annotated[
    str | None,
    typer.Option(
        "--robot", help="Robot name (default: robot.toml's, the mapping's, the folder's)."
    ),
]
IdOpt = Annotated[
    str | None, typer.Option("--recording-id", help="Recording id (default: the file name).")
]
SplitOpt = Annotated[SplitChoice | None, typer.Option("--split", help="Split hint.")]
ForceOpt = Annotated[bool, typer.Option("--force", help="Overwrite an existing recording.")]
FormatOpt = Annotated[TableChoice, typer.Option("--format", help="Recording table format.")]
LabelsOpt = Annotated[
    LabelChoice | None,
    typer.Option(
        "--labels",
        help="How labels are derived from the poses when the mapping maps none: poses (camera "
        "only) or fused (with the gyro and accelerometer); default: the mapping's [labels] mode.",
    ),
]


def format_command(name: str, fmt: "type[InputFormat]") -> "Command":
    """``dadyn import <name>`` for one input format class: its metavar and help from the
    class, the options every format shares."""

    def command(
        source: Annotated[Path, typer.Argument(metavar=fmt.argument, help=fmt.argument_help)],
        mapping: MappingOpt,
        out: OutOpt,
        robot: RobotOpt = None,
        recording_id: IdOpt = None,
        split: SplitOpt = None,
        force: ForceOpt = False,
        table_format: FormatOpt = TableChoice.parquet,
        labels: LabelsOpt = None,
    ) -> None:
        _run(name, source, mapping, out, robot, recording_id, split, force, table_format, labels)

    command.__doc__ = fmt.help
    single = typer.Typer(add_completion=False)
    single.command(name)(command)
    return typer.main.get_command(single)


def _broken_command(name: str, error: Exception) -> "Command":
    """A command for a format whose plugin fails to load: running it raises the error."""

    def command() -> None:
        raise error

    command.__doc__ = f"(fails to load; run dadyn plugins doctor) {error}"
    single = typer.Typer(add_completion=False)
    settings = {"ignore_unknown_options": True, "allow_extra_args": True}
    single.command(name, context_settings=settings)(command)
    return typer.main.get_command(single)
