"""``dadyn compare``: a thin command over :mod:`dadyn.compare`."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from dadyn.atomic import output_lock
from dadyn.cli.console import command_seconds, console
from dadyn.cli.errors import CliError
from dadyn.cli.options import (
    CacheOpt,
    ConfigOpt,
    ExecutorOpt,
    OverrideOpt,
    PrintConfigOpt,
    QuietOpt,
    RayAddressOpt,
    ScoreAgainstOpt,
    WorkersOpt,
    config_flags,
)
from dadyn.cli.run import print_config

if TYPE_CHECKING:
    from rich.table import Table

    from dadyn.compare import Cell, CompareResult
    from dadyn.compare.presets import Axes
    from dadyn.config_file import Overrides


AlignersOpt = Annotated[
    str | None, typer.Option(help="Comma-separated aligner plugins (default: the preset's).")
]
EncodersOpt = Annotated[
    str | None, typer.Option(help="Comma-separated encoder plugins (default: the preset's).")
]
AblationsOpt = Annotated[
    str | None,
    typer.Option(
        help="Comma-separated: dyn (λ_dyn = 0), align (λ_align = 0); for the first aligner "
        "and encoder, at every grid point (default: the preset's)."
    ),
]
GridOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--grid",
        help="KEY=V1,V2,...: sweep an experiment config key (train.lambda_align, "
        "aligner.params.sigma, window.length, ...), crossed with aligners, encoders and seeds; "
        "repeatable (the keys' product). Replaces the preset's values of KEY.",
    ),
]
PresetOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--preset",
        help="A named comparison (aligners: every built-in aligner, the default; ablations: "
        "the paper's, MMD without λ_dyn, without λ_align; lambda-sweep: every aligner × "
        "λ_align 0, 0.1, 0.5, 2; docs/compare.md) and/or a named experiment configuration "
        "(a dadyn.presets plugin: paper, recommended) as the base config; at most one of "
        "each, e.g. --preset recommended --preset lambda-sweep.",
    ),
]
MaxCellsOpt = Annotated[
    int, typer.Option(help="Refuse a grid of more cells than this, before any runs.")
]


def run_options(executor: str, ray_address: str | None, workers: int | None) -> dict[str, Any]:
    """The run options of ``compare`` and ``curve`` (``--workers``, ``--executor``,
    ``--ray-address``) as keyword arguments of ``run_compare`` / ``run_curve``."""
    if workers is not None and workers < 1:
        raise CliError(f"--workers must be at least 1, got {workers}")
    if ray_address is not None and executor != "ray":
        raise CliError(
            f"--ray-address is an option of --executor ray, not --executor {executor}; "
            "add --executor ray or leave out --ray-address"
        )
    params = {} if ray_address is None else {"address": ray_address}
    return {"workers": workers, "executor": executor, "executor_params": params}


def default_folder(kind: str, sources: str | Sequence[str], target: str) -> Path:
    """``runs/<kind>-<sources>-to-<target>`` for ``compare`` and ``curve`` without ``--out``,
    the robots by their display names (a robot folder's ``robot.toml`` name), several sources
    joined by ``+``."""
    from dadyn.folder_robot import robot_label
    from dadyn.names import safe_name

    shown = "+".join(robot_label(s) for s in ([sources] if isinstance(sources, str) else sources))
    name = f"{kind}-{shown}-to-{robot_label(target)}"
    return Path("runs") / safe_name(f"{kind} folder name", name, "--source/--target")


def _names(text: str, flag: str) -> tuple[str, ...]:
    names = [n.strip() for n in text.split(",")]
    if not any(names):
        raise CliError(f"{flag} names nothing")
    if not all(names):
        raise CliError(f"{flag} has an empty name in {text!r}")
    for name in names:
        if names.count(name) > 1:
            raise CliError(f"{flag} names {name!r} twice")
    return tuple(names)


def _seeds(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1 or str(value) != text.strip():
        raise CliError(f"--seeds must be a positive whole number of seeds, got {text!r}")
    return value


PER_CELL_FLAGS = {"aligner": "--aligners", "encoder": "--encoders", "seed": "--seeds"}
"""The config keys compare sets per cell, and the flag that gives them."""


def _overrides(items: list[str]) -> Overrides:
    """The ``-o`` items (:func:`dadyn.config_file.parse_overrides`); a key compare sets per
    cell is refused with the flag that gives it."""
    from dadyn.config_file import parse_overrides

    overrides = parse_overrides(items)
    for o in overrides.config:
        flag = PER_CELL_FLAGS.get(o.key[0])
        if flag is not None:
            raise CliError(
                f"-o {o.item}: compare sets {o.key[0]} per cell; use {flag}"
                + (
                    f", and -o {o.key[0]}s.<name>.<parameter>=<value> for parameters"
                    if o.key[0] != "seed"
                    else ""
                )
            )
    return overrides


def _cell(mean: float, std: float) -> str:
    return f"{mean:.4f}" if math.isnan(std) else f"{mean:.4f} ± {std:.4f}"


def _grid_axes(items: list[str]) -> list[tuple[str, tuple[str, ...]]]:
    """``--grid KEY=V1,V2,...`` flags as (key, value texts); the values are parsed and
    validated with the config (:func:`dadyn.compare.plan.grid_points`)."""
    from dadyn.config_file import ConfigFileError, split_item

    axes = []
    for item in items:
        try:
            key, values = split_item(item, "--grid")
        except ConfigFileError:
            raise CliError(
                f"--grid {item}: give KEY=V1,V2,... (--grid train.lambda_align=0,0.5)"
            ) from None
        axes.append((".".join(key), tuple(v.strip() for v in values.split(",")) if values else ()))
    return axes


def _presets(names: list[str]) -> tuple[str | None, str | None]:
    """The experiment preset and the grid preset among the ``--preset`` names (None where
    none is given)."""
    from dadyn.compare.presets import PRESETS
    from dadyn.registry import registry

    experiments = registry("presets").names()
    chosen: dict[str, list[str]] = {"experiment": [], "grid": []}
    for name in names:
        if name in PRESETS:
            chosen["grid"].append(name)
        elif name in experiments:
            chosen["experiment"].append(name)
        else:
            raise CliError(
                f"--preset {name}: no such preset; grid presets: {', '.join(sorted(PRESETS))}; "
                f"experiment presets: {', '.join(experiments)}"
            )
    for kind, given in chosen.items():
        if len(given) > 1:
            raise CliError(f"--preset: {' and '.join(given)} are both {kind} presets; give one")
    return (chosen["experiment"] or [None])[0], (chosen["grid"] or [None])[0]


def _axes(
    preset: str | None,
    aligners: str | None,
    encoders: str | None,
    ablations: str | None,
    grid: list[str],
) -> Axes:
    """The grid's aligners, encoders, swept keys and ablations: the preset's, each flag given
    laid over it."""
    from dadyn.compare.presets import resolve_axes

    return resolve_axes(
        preset,
        aligners=None if aligners is None else _names(aligners, "--aligners"),
        encoders=None if encoders is None else _names(encoders, "--encoders"),
        grid=_grid_axes(grid),
        ablations=None if ablations is None else _names(ablations, "--ablations"),
    )


def _rmse_table(result: CompareResult, yardstick: str) -> Table:
    """Every row of the grid, in the table's order: a row whose figures are the same in
    every aligner's cells (a baseline that does not use the aligner) once, as ``any``; the
    others once per aligner."""
    from rich.table import Table

    from dadyn.compare import ZERO_SHOT
    from dadyn.evaluate import metric_name

    metrics = [f"{metric_name('rmse', c, yardstick)}_{s}" for c in ("vx", "vy", "wz")
               for s in ("mean", "std")]  # fmt: skip
    scalers = ", ".join(sorted({cell.config.scaler.name for cell in result.cells})) or "–"
    table = Table(
        title=f"every row ({scalers} scaling): RMSE against the {yardstick}, mean ± std over "
        f"seeds (zero-shot on the target: {ZERO_SHOT})"
    )
    for col in ("model", "aligner", "encoder", "variant", "RMSE vx", "RMSE vy", "RMSE wz"):
        table.add_column(col, justify="right" if col.startswith("RMSE") else "left")
    frame = result.table
    for (model, encoder, variant), group in frame.groupby(
        ["model", "encoder", "variant"], sort=False
    ):
        same = len(group) > 1 and group[metrics].nunique(dropna=False).max() == 1
        for _, r in (group.iloc[:1] if same else group).iterrows():
            table.add_row(
                str(model),
                "any" if same else str(r["aligner"]),
                str(encoder),
                str(variant),
                *(_cell(r[metrics[2 * i]], r[metrics[2 * i + 1]]) for i in range(3)),
            )
    return table


def _divergence_table(result: CompareResult) -> Table:
    from rich.table import Table

    div = Table(title="each aligner's divergence on the test latents: none → aligned")
    for col in ("aligner", "encoder", "variant", "measure", "none", "aligned", "reduced"):
        div.add_column(col)
    groups = result.divergence.groupby(["aligner", "encoder", "variant", "measure"], sort=False)
    for (a, e, v, m), g in groups:
        div.add_row(
            a,
            e,
            v,
            m,
            f"{g['none'].mean():.4g}",
            f"{g['aligned'].mean():.4g}",
            f"{int(g['reduced'].sum())} of {len(g)} seeds",
        )
    return div


def _paired_table(result: CompareResult, yardstick: str) -> Table:
    """The zero-shot row's paired RMSE differences from the reference."""
    from rich.table import Table
    from rich.text import Text

    from dadyn.compare import ZERO_SHOT
    from dadyn.compare.analyse import CONFIDENCE_PCT
    from dadyn.compare.outputs import paired_text
    from dadyn.evaluate import metric_name

    rows = result.paired[result.paired["model"] == ZERO_SHOT]
    reference = str(rows["reference"].iloc[0])
    table = Table(
        title=f"{ZERO_SHOT}: paired RMSE difference from {reference} (against the {yardstick}) "
        "over seeds × test "
        f"recordings, mean [{CONFIDENCE_PCT} CI], Wilcoxon p (bold: significant)"
    )
    for col in ("aligner", "encoder", "variant", "pairs", "RMSE vx", "RMSE vy", "RMSE wz"):
        table.add_column(
            col, justify="left" if col in ("aligner", "encoder", "variant") else "right"
        )
    for (a, e, v), g in rows.groupby(["aligner", "encoder", "variant"], sort=False):
        by_metric = {r["metric"]: r for r in g.to_dict("records")}
        cells = [by_metric[metric_name("rmse", c, yardstick)] for c in ("vx", "vy", "wz")]
        table.add_row(
            a,
            e,
            v,
            str(int(g["n_pairs"].min())),
            *(Text(paired_text(r), style="bold" if r["significant"] else "") for r in cells),
        )
    return table


def _selection_table(result: CompareResult, yardstick: str) -> Table:
    """Each label-free score's Spearman ρ against the true zero-shot RMSE vx, and its pick."""
    from rich.table import Table

    ranks = result.selection_ranks
    table = Table(
        title="label-free selection of the zero-shot model: Spearman ρ against the target "
        f"RMSE vx on the {yardstick} (over cells / distinct models / combinations), the cell "
        "each score picks"
    )
    columns = ("score", "ρ cells", "ρ models", "ρ combinations", "picks", "its RMSE vx")
    for col in (*columns, "best RMSE vx"):
        table.add_column(col, justify="left" if col in ("score", "picks") else "right")
    cells = ranks[ranks["over"] == "cells"].set_index("score")
    models = ranks[ranks["over"] == "models"].set_index("score")
    combos = ranks[ranks["over"] == "combinations"].set_index("score")
    for score, r in cells.iterrows():
        table.add_row(
            str(score),
            f"{r['spearman_rho']:.3f}",
            f"{models.loc[score, 'spearman_rho']:.3f}",
            f"{combos.loc[score, 'spearman_rho']:.3f}",
            str(r["picked"]),
            f"{r['picked_error']:.4f}",
            f"{r['best_error']:.4f}",
        )
    return table


def _print_result(result: CompareResult, folder: Path, yardstick: str) -> None:
    from dadyn.compare import ZERO_SHOT, best_line
    from dadyn.execution.grid import cell_folder

    if not result.table.empty:
        console.print(_rmse_table(result, yardstick))
    if (result.paired["model"] == ZERO_SHOT).any():
        console.print(_paired_table(result, yardstick))
    if not result.divergence.empty:
        console.print(_divergence_table(result))
    if not result.selection.empty:
        console.print(_selection_table(result, yardstick))
    console.print(best_line(result.best), soft_wrap=True)
    console.print(
        f"cells: {result.count('ran')} run, {result.count('rerun')} rerun (config changed or "
        f"incomplete), {result.count('skipped')} skipped (finished), "
        f"{result.count('failed')} failed",
        soft_wrap=True,
    )
    console.print(f"results in {folder}/ ({command_seconds():.0f} s)", soft_wrap=True)
    for key, message in result.errors.items():
        trace = cell_folder(folder, key).traceback
        where = f" (traceback in {trace})" if trace.is_file() else ""
        typer.echo(f"error: cell {key} failed: {message}{where}", err=True)


@config_flags(exclude=PER_CELL_FLAGS)
def compare(
    flags: dict[str, object],
    aligners: AlignersOpt = None,
    encoders: EncodersOpt = None,
    seeds: Annotated[str, typer.Option(help="Seeds per combination (0, 1, …).")] = "3",
    ablations: AblationsOpt = None,
    grid: GridOpt = None,
    preset: PresetOpt = None,
    max_cells: MaxCellsOpt = 500,
    out: Annotated[
        Path | None, typer.Option(help="Comparison folder (default runs/compare-<robots>).")
    ] = None,
    config: ConfigOpt = None,
    override: OverrideOpt = None,
    workers: WorkersOpt = None,
    reference: Annotated[
        str | None,
        typer.Option(
            help="The aligner the others are compared against, paired over seeds × test "
            "recordings (default: none, when compared)."
        ),
    ] = None,
    executor: ExecutorOpt = "local",
    ray_address: RayAddressOpt = None,
    score_against: ScoreAgainstOpt = "labels",
    cache_dir: CacheOpt = None,
    print_config_only: PrintConfigOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Compare aligners × encoders × swept config keys over seeds: a table, a plot, paired
    differences from a reference aligner, each aligner's divergence, each swept key's
    sensitivity, and label-free model-selection scores ranked against the true target error.

    Finished cells (same resolved config) are skipped on a rerun; changed ones are rerun.
    """
    from dadyn.compare import CompareGrid, plan
    from dadyn.config_file import experiment_config_data
    from dadyn.evaluate import check_yardstick

    experiment_preset, grid_preset = _presets(list(preset or []))
    axes = _axes(grid_preset, aligners, encoders, ablations, list(grid or []))
    n_seeds = _seeds(seeds)
    check_yardstick(score_against)
    options = run_options(executor, ray_address, workers)
    overrides = _overrides(list(override or []))
    grid = CompareGrid(
        base=experiment_config_data(
            config,
            flags,
            overrides.without("aligners", "encoders"),
            cache_dir=cache_dir,
            preset=experiment_preset,
        ),
        seeds=n_seeds,
        aligner_params=overrides.params("aligners"),
        encoder_params=overrides.params("encoders"),
        reference=reference,
        max_cells=max_cells,
        **dataclasses.asdict(axes),
    )
    cells = plan(grid)
    if print_config_only:
        print_config(cells[0].config)
        return
    _run_and_print(cells, out, grid.reference, score_against, quiet, options)


def _run_and_print(
    cells: list[Cell],
    out: Path | None,
    reference: str | None,
    score_against: str,
    quiet: bool,
    options: dict[str, Any],
) -> None:
    """Run the grid's cells into its folder and print what they show; exit 1 when a cell
    failed."""
    from dadyn.cli.progress import RichReporter
    from dadyn.compare import run_compare

    first = cells[0].config
    folder = out or default_folder("compare", [c.name for c in first.sources], first.target.name)
    with output_lock(folder), RichReporter(console, quiet=quiet) as reporter:
        result = run_compare(cells, folder, reporter=reporter, reference=reference,
                             score_against=score_against, **options)  # fmt: skip
    _print_result(result, folder, score_against)
    if result.errors:
        raise typer.Exit(1)
