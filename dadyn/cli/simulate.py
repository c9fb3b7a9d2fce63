"""``dadyn simulate ROBOT [-o key=value] [--labels poses|fused] --out DIR``: a simulated robot's
dataset as canonical recordings; ``-o scale=0.5`` simulates a scaled copy of a built-in robot,
``--labels fused`` (or ``-o labels=fused``) labels it with the IMU-fused pipeline."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from dadyn.atomic import output_lock
from dadyn.cli.console import console
from dadyn.cli.errors import CliError
from dadyn.cli.robots import ROBOT_OVERRIDE_HELP

_FLAG_FOR_PARAM = {
    "minutes": "--minutes",
    "seed": "--seed",
    "data_dir": "--out",
    "cache_dir": "--out",
}
"""The robot parameters that say where its recordings come from, which this command's own
flags replace."""


class LabelChoice(StrEnum):
    poses = "poses"
    fused = "fused"


LABELS_HELP = (
    "Label pipeline: poses (camera only, the paper's; the default) or fused (heading and yaw "
    "rate from the gyro, fast velocity from the accelerometer)."
)


def _robot_params(override: list[str], labels: LabelChoice | None = None) -> dict[str, object]:
    """The ``-o`` overrides as the robot's parameters, with ``--labels`` as ``labels``; those
    that only say where its recordings come from are refused with the flag to use instead."""
    from dadyn.config_file import apply_overrides

    params = apply_overrides({}, override)
    for key in params:
        if key in _FLAG_FOR_PARAM:
            raise CliError(
                f"-o {key}: dadyn simulate does not take the robot's {key}; "
                f"use {_FLAG_FOR_PARAM[key]}"
            )
    if labels is not None:
        given = params.get("labels", labels.value)
        if given != labels.value:
            raise CliError(f"--labels {labels.value} and -o labels={given} disagree; give one")
        params["labels"] = labels.value
    return params


def simulate(
    robot: Annotated[str, typer.Argument(help="A simulated robot plugin (ucat, microcat).")],
    out: Annotated[Path, typer.Option(help="Folder for the canonical recordings.")],
    minutes: Annotated[float, typer.Option(help="Minutes of training data.")] = 20.0,
    seed: Annotated[int, typer.Option(help="Dataset seed.")] = 0,
    workers: Annotated[int, typer.Option(help="Parallel simulation processes.")] = 2,
    force: Annotated[bool, typer.Option(help="Overwrite existing recordings.")] = False,
    override: Annotated[
        list[str] | None, typer.Option("-o", "--override", help=ROBOT_OVERRIDE_HELP)
    ] = None,
    labels: Annotated[LabelChoice | None, typer.Option("--labels", help=LABELS_HELP)] = None,
) -> None:
    """Simulate a robot's dataset: training, validation and three test recordings."""
    import time

    from dadyn.data.io import read_recording
    from dadyn.sim.dataset import simulate_dataset
    from dadyn.sim.robot import simulated_robot

    if minutes <= 0:
        raise CliError(f"--minutes must be positive, got {minutes:g}")
    plugin = simulated_robot(robot, _robot_params(list(override or []), labels))
    name = plugin.descriptor().name
    started = time.perf_counter()
    with output_lock(out):
        paths = simulate_dataset(
            plugin.descriptor(),
            plugin.hydrodynamics(),
            minutes=minutes,
            seed=seed,
            out_dir=out,
            force=force,
            workers=workers,
            settings=plugin.sim_settings(),
        )
    table = Table(title=f"{name}: {len(paths)} recordings in {out}")
    for col in ("recording", "split", "rows", "minutes"):
        table.add_column(col)
    for path in paths:
        rec = read_recording(path, validate=False)
        table.add_row(
            rec.recording_id, str(rec.meta.split), str(len(rec.table)), f"{rec.duration / 60:.1f}"
        )
    console.print(table)
    console.print(f"simulated in {time.perf_counter() - started:.1f} s")
