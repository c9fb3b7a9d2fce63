"""``dadyn simulate ROBOT [-o key=value] [--labels poses|fused] --out DIR``: a simulated robot's
dataset as canonical recordings; ``-o scale=0.5`` simulates a scaled copy of a built-in robot,
``--labels fused`` (or ``-o labels=fused``) labels it with the IMU-fused pipeline. A robot
folder or ``twin:REF`` simulates the robot's twin (:mod:`dadyn.sim.twin`), ``--randomise``
drawing its uncertain figures per recording."""

from __future__ import annotations

import math
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dadyn.atomic import output_lock
from dadyn.cli.console import console
from dadyn.cli.errors import CliError
from dadyn.cli.robots import ROBOT_OVERRIDE_HELP
from dadyn.sim.plan import (
    N_TEST,
    TEST_MINUTES,
    VAL_MINUTES,
    SplitMinutes,
    resolve_splits,
    split_minutes,
)

if TYPE_CHECKING:
    from dadyn.sim.robot import SimulatedRobot

_FLAG_FOR_PARAM = {
    "minutes": "--minutes",
    "val_minutes": "--val-minutes",
    "test_minutes": "--test-minutes",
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


RANDOMISE_HELP = (
    "A twin only: draw its uncertain hydrodynamic figures per recording from their ranges "
    "(seeded by --seed; the ranges and draws go into dataset.json)."
)


def _simulated_robot(robot: str, params: dict[str, object], randomise: bool) -> SimulatedRobot:
    """The plugin's simulated robot, or the twin of a robot folder or ``twin:REF`` (through
    the one robot resolver, :func:`dadyn.folder_robot.resolve_robot`)."""
    from dadyn.folder_robot import TWIN_PREFIX, is_robot_path, resolve_robot
    from dadyn.sim.robot import SimulatedRobot, simulated_robot

    if not (robot.startswith(TWIN_PREFIX) or is_robot_path(robot)):
        if randomise:
            raise CliError(
                f"--randomise draws a twin's figures; give {TWIN_PREFIX}{robot} (the twin "
                f"derived from {robot}'s descriptor) or a robot folder"
            )
        return simulated_robot(robot, params)
    ref = robot if robot.startswith(TWIN_PREFIX) else f"{TWIN_PREFIX}{robot}"
    twin = resolve_robot(ref, {**params, **({"randomise": True} if randomise else {})})
    assert isinstance(twin, SimulatedRobot)
    return twin


def _splits(val_minutes: float | None, test_minutes: float | None) -> SplitMinutes:
    """``--val-minutes`` and ``--test-minutes``, each a positive, finite number where given."""
    for flag, value in (("--val-minutes", val_minutes), ("--test-minutes", test_minutes)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise CliError(f"{flag} must be a positive number of minutes, got {value:g}")
    return resolve_splits(split_minutes(val_minutes, test_minutes))


def simulate(
    robot: Annotated[
        str,
        typer.Argument(
            help="A simulated robot plugin (ucat, microcat), a robot folder (its twin) or "
            "twin:REF (the twin derived from REF's descriptor)."
        ),
    ],
    out: Annotated[Path, typer.Option(help="Folder for the canonical recordings.")],
    minutes: Annotated[float, typer.Option(help="Minutes of training data.")] = 20.0,
    val_minutes: Annotated[
        float | None,
        typer.Option(help=f"Minutes of the validation recording (default {VAL_MINUTES:g})."),
    ] = None,
    test_minutes: Annotated[
        float | None,
        typer.Option(
            help=f"Minutes of each of the {N_TEST} test recordings (default {TEST_MINUTES:g})."
        ),
    ] = None,
    seed: Annotated[int, typer.Option(help="Dataset seed.")] = 0,
    workers: Annotated[int, typer.Option(help="Parallel simulation processes.")] = 2,
    force: Annotated[bool, typer.Option(help="Overwrite existing recordings.")] = False,
    override: Annotated[
        list[str] | None, typer.Option("-o", "--override", help=ROBOT_OVERRIDE_HELP)
    ] = None,
    labels: Annotated[LabelChoice | None, typer.Option("--labels", help=LABELS_HELP)] = None,
    randomise: Annotated[bool, typer.Option("--randomise", help=RANDOMISE_HELP)] = False,
    max_minutes: Annotated[
        float | None,
        typer.Option(
            help="Memory budget: the most --minutes accepted (default $DADYN_MAX_MINUTES, "
            "else 600); a larger dataset is refused before it is simulated."
        ),
    ] = None,
) -> None:
    """Simulate a robot's dataset: training, validation and three test recordings (their
    total is printed before anything is simulated)."""
    import time

    from dadyn.data.io import read_recording
    from dadyn.sim.budget import check_dataset_minutes
    from dadyn.sim.dataset import simulate_dataset
    from dadyn.sim.twin import TwinRobot

    splits = _splits(val_minutes, test_minutes)
    plugin = _simulated_robot(robot, _robot_params(list(override or []), labels), randomise)
    check_dataset_minutes(
        minutes, plugin.descriptor().sample_rate, max_minutes=max_minutes, splits=splits
    )
    twin = plugin.figures(minutes=minutes, seed=seed) if isinstance(plugin, TwinRobot) else None
    name = plugin.descriptor().name
    console.print(f"simulating {name}: {splits.describe(minutes)} into {out}", soft_wrap=True)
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
            twin=twin,
            splits=splits,
        )
    from rich.table import Table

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
