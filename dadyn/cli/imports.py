"""``dadyn import csv|parquet|rosbag INPUT --mapping MAP.toml --out DIR``: lab logs → canonical
recordings, with the import report printed as a table."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

if TYPE_CHECKING:
    from dadyn.importers.report import ImportReport

import_app = typer.Typer(
    help="Import lab logs (CSV, Parquet, ROS 1/2 bags) as canonical recordings.",
    no_args_is_help=True,
)
console = Console()


class SplitChoice(StrEnum):
    train = "train"
    val = "val"
    test = "test"


class TableChoice(StrEnum):
    parquet = "parquet"
    csv = "csv"


def report_table(report: ImportReport) -> Table:
    """The import report as a rich table: one row per canonical column."""
    table = Table(
        title=f"{escape(report.recording_id)}: {report.rows_in} rows in, {report.rows_out} rows "
        f"out at {report.sample_rate:g} Hz",
    )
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
) -> None:
    from dadyn.data.validate import RecordingError
    from dadyn.importers import ImporterError, import_log
    from dadyn.registry import PluginError

    try:
        result = import_log(
            kind,  # type: ignore[arg-type]
            source,
            mapping,
            out,
            robot=robot,
            recording_id=recording_id,
            split=split.value if split else None,  # type: ignore[arg-type]
            force=force,
            table_format=table_format.value,  # type: ignore[arg-type]
        )
    except (ImporterError, RecordingError, FileExistsError, PluginError) as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(1) from None
    report = result.report
    console.print(report_table(report))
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


Input = Annotated[Path, typer.Argument(metavar="INPUT", help="The log to import.")]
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


@import_app.command("csv")
def import_csv(
    source: Input,
    mapping: MappingOpt,
    out: OutOpt,
    robot: RobotOpt = None,
    recording_id: IdOpt = None,
    split: SplitOpt = None,
    force: ForceOpt = False,
    table_format: FormatOpt = TableChoice.parquet,
) -> None:
    """Import a CSV log."""
    _run("csv", source, mapping, out, robot, recording_id, split, force, table_format)


@import_app.command("parquet")
def import_parquet(
    source: Input,
    mapping: MappingOpt,
    out: OutOpt,
    robot: RobotOpt = None,
    recording_id: IdOpt = None,
    split: SplitOpt = None,
    force: ForceOpt = False,
    table_format: FormatOpt = TableChoice.parquet,
) -> None:
    """Import a Parquet log."""
    _run("parquet", source, mapping, out, robot, recording_id, split, force, table_format)


@import_app.command("rosbag")
def import_rosbag(
    source: Annotated[
        Path, typer.Argument(metavar="BAG", help="A ROS 1 .bag file or a ROS 2 bag folder.")
    ],
    mapping: MappingOpt,
    out: OutOpt,
    robot: RobotOpt = None,
    recording_id: IdOpt = None,
    split: SplitOpt = None,
    force: ForceOpt = False,
    table_format: FormatOpt = TableChoice.parquet,
) -> None:
    """Import a ROS 1 or ROS 2 bag."""
    _run("rosbag", source, mapping, out, robot, recording_id, split, force, table_format)
