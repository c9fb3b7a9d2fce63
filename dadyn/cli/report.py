"""``dadyn report RUN_DIR``: re-render a run folder's plots and report from its saved files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dadyn.atomic import output_lock
from dadyn.cli.errors import CliError


def report(
    run_dir: Annotated[Path, typer.Argument(help="A run folder written by `dadyn run`.")],
    smooth: Annotated[
        float,
        typer.Option(help="Moving-average window of the prediction plots, in seconds."),
    ] = 2.0,
) -> None:
    """Re-render plots/, report.md and report.html from a run folder, without retraining.

    Reads results.json, results.csv, predictions.npz, embeddings.npz and manifest.json.
    """
    from dadyn.report.render import render_report
    from dadyn.report.saved import check_run_folder

    if not smooth > 0:
        raise CliError(f"--smooth must be a positive number of seconds, got {smooth}")
    check_run_folder(run_dir)
    with output_lock(run_dir, what="RUN_DIR"):
        written = render_report(run_dir, smooth_s=smooth)
    pngs = [p for p in written if p.suffix == ".png"]
    typer.echo(f"report: {written[1]} and {written[0]}")
    if pngs:
        typer.echo(f"plots: {len(pngs)} figures, PNG and SVG, in {pngs[0].parent}/")
