"""``dadyn export RUN_DIR --model NAME --format onnx|torchscript --out FILE``: one row of a
run as a self-contained model for the robot, with ``FILE.json`` beside it."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer


class FormatChoice(StrEnum):
    onnx = "onnx"
    torchscript = "torchscript"


def export(
    run_dir: Annotated[Path, typer.Argument(help="A run folder written by `dadyn run`.")],
    model: Annotated[
        str, typer.Option("--model", help="The row to export, e.g. 'AE source head'.")
    ],
    out: Annotated[Path, typer.Option("--out", help="The model file to write.")],
    fmt: Annotated[
        FormatChoice, typer.Option("--format", help="onnx (onnxruntime) or torchscript.")
    ] = FormatChoice.onnx,
    force: Annotated[bool, typer.Option(help="Replace FILE and FILE.json.")] = False,
) -> None:
    """Export a row of a run: raw canonical samples in, (vx, vy, wz) in SI units out.

    The feature scaling and any probe are fitted again from the run's recordings (they are
    deterministic), so the robots' data must be where the run read it.
    """
    from dadyn.export import export_row
    from dadyn.export.metadata import sidecar_of

    path = export_row(run_dir, model, fmt.value, out, force=force)
    size = path.stat().st_size / 1024
    typer.echo(f"exported {model!r} ({fmt.value}, {size:.0f} KiB): {path} and {sidecar_of(path)}")
