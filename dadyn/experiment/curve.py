"""The label-efficiency curve: every row's error against the target's labelled minutes.

A curve is a grid of runs, one per budget × seed (:func:`plan_curve`), each the run of
``dadyn run --target-minutes M --seed k``. Each cell's table is kept under
``<out>/cells/<key>/`` with the config it ran under and, written last, the completion marker
(:class:`~dadyn.run_folder.RunFolder`'s names; each file's SHA-256). The cells run through
the grid runner of ``dadyn compare`` (:mod:`dadyn.execution.grid`, its one completion rule):
a rerun skips the cells whose config is unchanged and whose files are those the marker vouches
for; the others run again, with a line saying why (:func:`run_curve`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from dadyn.atomic import atomic_path, atomic_write_text
from dadyn.errors import DadynError
from dadyn.evaluate import (
    METRIC_COLUMNS,
    metric_name,
    present_metric_columns,
    require_yardstick,
    yardsticks_of,
)
from dadyn.execution import DEFAULT_EXECUTOR, create_executor
from dadyn.execution.grid import GridSpec, cell_folder, run_grid
from dadyn.experiment.budget import check_budgets
from dadyn.experiment.config import ExperimentConfig, TargetLabels, resolve_config
from dadyn.experiment.rows import TARGET_ONLY
from dadyn.experiment.run import load_dataset, run_experiment
from dadyn.integrity import write_marker
from dadyn.progress import NullReporter, Reporter
from dadyn.run_folder import RunFolder

if TYPE_CHECKING:
    from matplotlib.figure import Figure

METRICS: tuple[str, ...] = tuple(METRIC_COLUMNS)
"""The metrics against the labels; ``curve.csv`` also has every other yardstick's the cells
scored (:data:`~dadyn.evaluate.ALL_METRIC_COLUMNS`)."""
CURVE_COLUMNS: tuple[str, ...] = ("model", "minutes", "seed", *METRICS)
"""The columns of ``curve.csv``: one row per model × minutes × seed."""

BREAK_EVEN_TOLERANCE = 0.05
"""Target-only breaks even where its mean RMSE vx is within this fraction of the best
transfer row's."""


@dataclass(frozen=True)
class CurveCell:
    """One run of the curve: a budget, a seed and the resolved config they give."""

    minutes: float
    seed: int
    config: ExperimentConfig

    @property
    def key(self) -> str:
        """The cell's folder name under ``<out>/cells``."""
        return f"min{self.minutes:g}-seed{self.seed}"

    def config_json(self) -> dict[str, Any]:
        return json.loads(json.dumps(self.config.model_dump(mode="json")))


def plan_curve(base: ExperimentConfig, minutes: Sequence[float], seeds: int) -> list[CurveCell]:
    """The cells of ``minutes`` × seeds 0 … ``seeds`` − 1 over ``base`` (its validation
    budget kept), every config resolved before anything trains."""
    if seeds < 1:
        raise DadynError(f"seeds must be at least 1, got {seeds}")
    if not minutes:
        raise DadynError("the curve needs at least one budget in minutes")
    if len(set(minutes)) < len(minutes) or any(m < 0 for m in minutes):
        raise DadynError(f"budgets must be distinct and ≥ 0 minutes, got {list(minutes)}")
    cells = []
    for m in sorted(minutes):
        labels = TargetLabels(minutes=m, val_minutes=base.target_labels.val_minutes)
        for seed in range(seeds):
            cfg = base.model_copy(update={"target_labels": labels, "seed": seed})
            cells.append(CurveCell(float(m), seed, resolve_config(cfg)))
    return cells


def check_curve_budgets(cells: Sequence[CurveCell]) -> None:
    """Refuse, before any cell trains, a budget the target cannot meet (the error of
    :func:`dadyn.experiment.budget.check_budgets`: the robot, the budget, the minutes it has).

    The target's recordings are loaded once, with the first cell's config: the cells of a
    curve differ only in budget and seed, neither of which changes the recordings.
    """
    if not cells:
        return
    data = load_dataset(cells[0].config)
    for cell in cells:
        check_budgets(cell.config, data)


def _table_problem(folder: RunFolder) -> str | None:
    """Why a cell's ``results.csv`` is not a table of models and numbers; None when it is."""
    path = folder.results_csv
    try:
        table = pd.read_csv(path)
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        return f"{path} cannot be read ({exc})"
    if "model" not in table.columns:
        return f"{path} has no column 'model'"
    for column in present_metric_columns(table):
        bad = pd.to_numeric(table[column], errors="coerce").isna() & table[column].notna()
        if bad.any():
            row = int(bad.to_numpy().nonzero()[0][0])
            return (
                f"{path}: column {column!r}, row {row}: {table[column].iloc[row]!r} is not a number"
            )
    return None


def _run_cell(config_json: dict[str, Any], folder: str) -> None:
    """Run one cell and write its table, budget and config into ``folder``, atomically, then
    its completion marker."""
    config = ExperimentConfig.model_validate(config_json)
    cell = RunFolder(Path(folder))
    cell.complete_marker.unlink(missing_ok=True)
    res = run_experiment(config)
    cell.path.mkdir(parents=True, exist_ok=True)
    summary = {k: res.dataset_summary[k] for k in ("label_budget", "skipped_rows")}
    atomic_write_text(cell.results_csv, res.table.to_csv(index=False), force=True)
    atomic_write_text(cell.budget, json.dumps(summary, indent=2) + "\n", force=True)
    atomic_write_text(cell.config, json.dumps(config_json, indent=2) + "\n", force=True)
    write_marker(cell.path)


CELL_SPEC = GridSpec(
    stage="curve",
    job=_run_cell,
    required=RunFolder.CURVE_CELL_FILES,
    record=RunFolder.CONFIG,
    content=_table_problem,
)
"""A curve cell for the grid runner (:mod:`dadyn.execution.grid`): its table, budget and
config (:data:`~dadyn.run_folder.RunFolder.CURVE_CELL_FILES`), the table one of numbers, the
config the cell's. The cells record no plugins, so ``provenance`` is not checked."""


class CurveError(DadynError):
    """Cells of a curve that raised; the others ran and are kept for the rerun."""


def run_curve(
    cells: Sequence[CurveCell],
    out: Path,
    *,
    workers: int = 1,
    reporter: Reporter | None = None,
    executor: str = DEFAULT_EXECUTOR,
    executor_params: Mapping[str, Any] | None = None,
) -> tuple[pd.DataFrame, int]:
    """Run the cells not finished under ``out`` (:func:`dadyn.execution.grid.cell_problem` of
    :data:`CELL_SPEC`) and gather every cell's table: the ``curve.csv`` frame, and how many
    cells ran.

    The cells run through the grid runner (:func:`dadyn.execution.grid.run_grid`) on the
    ``executor`` plugin (``local``: in this process for one worker, else in ``workers``
    spawned processes, one torch thread each; ``ray``: Ray tasks, with ``executor_params``
    such as ``address``), which is refused before any cell trains when it cannot be used. A
    finished cell whose files changed is run again with a
    :class:`~dadyn.integrity.CellChangedWarning`. After the last cell, every cell counted as
    done is checked again and one no longer finished is run once more. A cell that raises,
    or is still not finished, is reported (``failed`` in the progress) and the others go on;
    then a :class:`CurveError` names every failed cell.
    """
    reporter = reporter or NullReporter()
    runner = create_executor(executor, executor_params, workers=workers)
    check_curve_budgets(cells)
    outcome = run_grid(CELL_SPEC, cells, out, runner, reporter)
    failed = {
        **outcome.failed,
        **{k: f"its folder changed after it finished: {p}" for k, p in outcome.lost.items()},
    }
    if failed:
        raise CurveError(
            f"{len(failed)} of {len(cells)} curve cells failed (the others are kept; rerun to "
            "retry): " + "; ".join(f"{k}: {m}" for k, m in failed.items())
        )
    frames = []
    for c in cells:
        table = pd.read_csv(cell_folder(out, c.key).results_csv)
        frames.append(table.assign(minutes=c.minutes, seed=c.seed))
    curve = pd.concat(frames, ignore_index=True)
    ran = {*outcome.ran, *outcome.rerun}
    return curve[["model", "minutes", "seed", *present_metric_columns(curve)]], len(ran)


def curve_summary(curve: pd.DataFrame) -> pd.DataFrame:
    """Mean and std over seeds of each metric, per model × minutes (models in the order of
    the budget with the most rows, then any others; budgets ascending)."""
    widest = curve.groupby("minutes")["model"].nunique().idxmax()
    order = list(dict.fromkeys([*curve[curve["minutes"] == widest]["model"], *curve["model"]]))
    grouped = curve.groupby(["model", "minutes"], sort=False)[present_metric_columns(curve)]
    stats = grouped.agg(["mean", "std"])
    stats.columns = [f"{m}_{s}" for m, s in stats.columns]
    stats = stats.reset_index()
    stats["model"] = pd.Categorical(stats["model"], categories=order)
    stats = stats.sort_values(["model", "minutes"], kind="stable")
    stats["model"] = stats["model"].astype(str)
    return stats.reset_index(drop=True)


def break_even(
    summary: pd.DataFrame, tolerance: float = BREAK_EVEN_TOLERANCE, yardstick: str = "labels"
) -> dict[str, Any] | None:
    """The fewest minutes at which target-only's mean RMSE vx (against ``yardstick``) is
    within ``tolerance`` of the best other row's at the same budget (None when it never is)."""
    col = f"{metric_name('rmse', 'vx', yardstick)}_mean"
    for m in sorted(summary["minutes"].unique()):
        at = summary[summary["minutes"] == m]
        own = at[at["model"] == TARGET_ONLY][col]
        rest = at[(at["model"] != TARGET_ONLY) & at[col].notna()]
        if own.empty or rest.empty:
            continue
        best = rest.loc[rest[col].idxmin()]
        if float(own.iloc[0]) <= (1 + tolerance) * float(best[col]):
            return {
                "minutes": float(m),
                "target_only": float(own.iloc[0]),
                "best_model": str(best["model"]),
                "best": float(best[col]),
                "score_against": yardstick,
            }
    return None


def _cell_text(mean: float, std: float) -> str:
    if math.isnan(mean):
        return "–"
    return f"{mean:.4f}" if math.isnan(std) else f"{mean:.4f} ± {std:.4f}"


def curve_markdown(
    summary: pd.DataFrame, even: dict[str, Any] | None, seeds: int, yardstick: str = "labels"
) -> str:
    """``curve.md``: RMSE against ``yardstick``, mean ± std over seeds per model × minutes,
    and the break-even."""
    cols = [metric_name("rmse", c, yardstick) for c in ("vx", "vy", "wz")]
    lines = [
        f"# Label-efficiency curve: RMSE on the target's test recordings against the "
        f"{yardstick}, mean ± std over {seeds} seed(s)",
        "",
        "| model | minutes | RMSE vx | RMSE vy | RMSE wz |",
        "|---|---:|---:|---:|---:|",
    ]
    for _, r in summary.iterrows():
        cells = [_cell_text(r[f"{c}_mean"], r[f"{c}_std"]) for c in cols]
        lines.append(f"| {r['model']} | {r['minutes']:g} | " + " | ".join(cells) + " |")
    lines.append("")
    if even is None:
        lines.append(
            f"Break-even: target-only never comes within {BREAK_EVEN_TOLERANCE:.0%} of the "
            "best transfer row's RMSE vx on these budgets."
        )
    else:
        lines.append(
            f"Break-even: at {even['minutes']:g} min target-only's RMSE vx "
            f"({even['target_only']:.4f}) is within {BREAK_EVEN_TOLERANCE:.0%} of, or below, "
            f"the best transfer row's ({even['best_model']}: {even['best']:.4f})."
        )
    return "\n".join(lines) + "\n"


def curve_figure(summary: pd.DataFrame, yardstick: str = "labels") -> Figure:
    """RMSE vx against ``yardstick`` over labelled minutes (symmetric log x, so that 0 min
    shows, ticked at the measured minutes in plain numbers), one line per model that
    estimates vx, a band for ± std."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    col = metric_name("rmse", "vx", yardstick)
    fig = Figure(figsize=(7, 4.5))
    ax = fig.subplots()
    for model, g in summary.groupby("model", sort=False):
        if g[f"{col}_mean"].isna().all():
            continue
        x, y = g["minutes"].to_numpy(), g[f"{col}_mean"].to_numpy()
        std = g[f"{col}_std"].fillna(0).to_numpy()
        (line,) = ax.plot(x, y, marker="o", label=str(model))
        ax.fill_between(x, y - std, y + std, color=line.get_color(), alpha=0.15)
    positive = summary["minutes"][summary["minutes"] > 0]
    ax.set_xscale("symlog", linthresh=float(positive.min()) if len(positive) else 1.0)
    ax.xaxis.set_major_locator(FixedLocator(sorted(summary["minutes"].unique())))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xlabel("labelled target minutes")
    ax.set_ylabel(f"RMSE vx against the {yardstick} [m/s]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_curve(summary: pd.DataFrame, out: Path, yardstick: str = "labels") -> list[Path]:
    """``curve.png`` and ``curve.svg`` of :func:`curve_figure`, each written atomically."""
    fig = curve_figure(summary, yardstick)
    files = [out / "curve.png", out / "curve.svg"]
    for f in files:
        with atomic_path(f, force=True) as tmp:
            fig.savefig(tmp, dpi=150, format=f.suffix.removeprefix("."))
    return files


def write_curve(
    curve: pd.DataFrame, out: Path, seeds: int, yardstick: str = "labels"
) -> tuple[list[Path], Any]:
    """Write ``curve.csv`` (every yardstick), ``curve.md`` and the plots (against
    ``yardstick``) into ``out``, each atomically (replacing them); the files and the
    break-even.

    Raises
    ------
    DadynError
        The cells were not scored against ``yardstick``.
    """
    require_yardstick(yardsticks_of(curve), yardstick, what="the curve's cells")
    out.mkdir(parents=True, exist_ok=True)
    summary = curve_summary(curve)
    even = break_even(summary, yardstick=yardstick)
    atomic_write_text(out / "curve.csv", curve.to_csv(index=False), force=True)
    atomic_write_text(out / "curve.md", curve_markdown(summary, even, seeds, yardstick), force=True)
    return [out / "curve.csv", out / "curve.md", *plot_curve(summary, out, yardstick)], even
