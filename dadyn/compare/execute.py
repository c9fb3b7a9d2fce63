"""Executing a comparison: run the planned cells that are not finished, then analyse and write.

The cells run through the grid runner :func:`dadyn.execution.grid.run_grid` (:data:`CELL_SPEC`):
a cell whose results are on disk, unchanged, under the same resolved config and plugins is
skipped; a cell whose manifest holds another config is rerun, never reused; one whose plugins
changed is rerun with a line. An ``executors`` plugin runs the cells (:mod:`dadyn.execution`):
by default ``local``, in separate processes (spawned, one torch thread each) when more than
one worker is asked for, else in this process.
"""

from __future__ import annotations

import contextlib
import json
import time
import traceback
import uuid
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import pandas as pd

from dadyn.atomic import atomic_write_text
from dadyn.compare import outputs as report
from dadyn.compare.analyse import (
    ZERO_SHOT,
    best_combination,
    divergence_table,
    paired_table,
    summary_table,
)
from dadyn.compare.plan import Cell, CompareError, reference_aligner
from dadyn.compare.selection import selection_ranks, selection_table, write_selection_inputs
from dadyn.compare.sensitivity import sensitivity_table
from dadyn.data.dataset import TransferDataset
from dadyn.evaluate import check_yardstick, require_yardstick, yardsticks_of
from dadyn.execution import DEFAULT_EXECUTOR, create_executor
from dadyn.execution.grid import GridOutcome, GridSpec, cell_folder, cell_problem, run_grid
from dadyn.experiment import ExperimentConfig, load_dataset, run_experiment
from dadyn.progress import NullReporter, Reporter
from dadyn.report.manifest import plugins_changed, plugins_used
from dadyn.report.run_folder import write_run
from dadyn.run_folder import RunFolder

CellStatus = Literal["skipped", "ran", "rerun", "failed"]


@dataclass
class CompareResult:
    """What a comparison did and found."""

    out: Path
    cells: list[Cell]
    status: dict[str, CellStatus]
    errors: dict[str, str]
    table: pd.DataFrame
    divergence: pd.DataFrame
    best: dict[str, Any] | None
    files: list[Path]
    paired: pd.DataFrame
    sensitivity: pd.DataFrame = field(default_factory=pd.DataFrame)
    """Each swept key's errors per value (:func:`~dadyn.compare.sensitivity.sensitivity_table`)."""
    selection: pd.DataFrame = field(default_factory=pd.DataFrame)
    """Every cell's label-free scores and true error (:func:`~dadyn.compare.selection.
    selection_table`)."""
    selection_ranks: pd.DataFrame = field(default_factory=pd.DataFrame)
    """Each score's Spearman ρ and pick (:func:`~dadyn.compare.selection.selection_ranks`)."""

    def count(self, status: CellStatus) -> int:
        """How many cells ended with ``status``."""
        return sum(1 for s in self.status.values() if s == status)


def _plugins_problem(manifest: dict[str, Any], config: dict[str, Any]) -> str | None:
    """Why the plugins a cell's ``manifest`` records are not those its ``config`` names now
    (another version or module), or None: a cell's fingerprint is its config and its
    plugins."""
    return plugins_changed(manifest.get("plugins"), plugins_used(config))


def is_finished(out: Path, cell: Cell) -> bool:
    """Whether the cell's run folder holds a complete, unchanged run written under its config
    with the plugins it would use now (:func:`dadyn.execution.grid.cell_problem`)."""
    return cell_problem(CELL_SPEC, out, cell) is None


_WORKER_DATA: dict[str, dict[str, TransferDataset]] = {}
"""A process's datasets per data config, for every cell of one comparison it runs (keyed by
the comparison's id: a Ray worker may outlive a comparison, and keeps only the latest's)."""


def _data_key(config: ExperimentConfig) -> str:
    dump = config.model_dump(mode="json")
    return json.dumps({k: dump[k] for k in ("source", "target", "window", "scaler")})


def _worker_datasets(run: str) -> dict[str, TransferDataset]:
    if run not in _WORKER_DATA:
        _WORKER_DATA.clear()
        _WORKER_DATA[run] = {}
    return _WORKER_DATA[run]


def _run_cell(
    config_json: dict[str, Any],
    folder: str,
    datasets: dict[str, TransferDataset] | None = None,
) -> float:
    """Run one cell into ``folder`` (overwriting it), resuming the training stages an
    interrupted attempt checkpointed there, on ``datasets`` (each data config's, filled as
    needed; None: loaded for this cell alone); returns its wall time in seconds. A cell that
    raises leaves its traceback in ``folder`` (``traceback.txt``)."""
    cell = RunFolder(Path(folder))
    try:
        return _train_cell(config_json, cell, {} if datasets is None else datasets)
    except Exception:
        with contextlib.suppress(OSError):
            cell.path.mkdir(parents=True, exist_ok=True)
            atomic_write_text(cell.traceback, traceback.format_exc(), force=True)
        raise


def _cell_job(config_json: dict[str, Any], folder: str, run: str) -> float:
    """One cell as an executor's job: :func:`_run_cell` on this process's datasets of the
    comparison ``run``."""
    return _run_cell(config_json, folder, _worker_datasets(run))


def _train_cell(
    config_json: dict[str, Any], folder: RunFolder, datasets: dict[str, TransferDataset]
) -> float:
    config = ExperimentConfig.model_validate(config_json)
    key = _data_key(config)
    if key not in datasets:
        datasets[key] = load_dataset(config)
    started = time.perf_counter()
    results = run_experiment(config, data=datasets[key], checkpoint_dir=folder.checkpoints)
    wall = time.perf_counter() - started
    folder.complete_marker.unlink(missing_ok=True)
    folder.traceback.unlink(missing_ok=True)
    write_selection_inputs(results.selection_inputs, folder.path)
    write_run(results, folder.path, force=True, wall_time=wall, render=False)
    return wall


def _load_datasets(cells: Sequence[Cell]) -> dict[str, TransferDataset]:
    """Each data config's dataset, loaded once before any cell runs: a bad data folder fails
    here, once, and a simulated dataset is cached before worker processes look for it."""
    datasets: dict[str, TransferDataset] = {}
    for cell in cells:
        key = _data_key(cell.config)
        if key not in datasets:
            try:
                datasets[key] = load_dataset(cell.config)
            except Exception as exc:
                raise CompareError(
                    f"cannot load the robots' recordings: {type(exc).__name__}: {exc}"
                ) from exc
    return datasets


@contextlib.contextmanager
def _batch(todo: Sequence[Cell]) -> Iterator[tuple[str]]:
    """Around each batch of cells: every data config's dataset loaded once, before any cell
    runs (a cell run in this process reads it), and the comparison's id for the jobs."""
    datasets = _load_datasets(todo)
    run = uuid.uuid4().hex
    _WORKER_DATA.clear()
    _WORKER_DATA[run] = datasets
    try:
        yield (run,)
    finally:
        _WORKER_DATA.clear()


def _zero_shot_rmse(folder: RunFolder) -> dict[str, float]:
    """The cell's zero-shot RMSE vx for the progress line (none when its table cannot be
    read: the check after the last cell reports that)."""
    try:
        table = pd.read_csv(folder.results_csv)
        row = table[table["model"] == ZERO_SHOT]
        return {f"{ZERO_SHOT} RMSE vx": float(row["rmse_vx"].iloc[0])} if len(row) else {}
    except (OSError, ValueError, KeyError):
        return {}


def _check_cells(cells: Sequence[Cell], workers: int | None) -> None:
    if not cells:
        raise CompareError("no cells to compare; plan a grid with dadyn.compare.plan")
    keys = [c.key for c in cells]
    for key in keys:
        if keys.count(key) > 1:
            raise CompareError(f"cell {key!r} is given twice; pass the cells plan() returns")
    if workers is not None and workers < 1:
        raise CompareError(f"workers must be at least 1, got {workers}")


def run_compare(
    cells: Sequence[Cell],
    out: Path,
    *,
    workers: int | None = None,
    reporter: Reporter | None = None,
    reference: str | None = None,
    executor: str = DEFAULT_EXECUTOR,
    executor_params: Mapping[str, Any] | None = None,
    score_against: str = "labels",
) -> CompareResult:
    """Run the unfinished cells, then write the table, plot and divergences.

    Parameters
    ----------
    cells
        What to compare, as :func:`~dadyn.compare.plan.plan` returns it (configs resolved).
    out
        The comparison folder; cells go to ``out/cells``.
    workers
        Cells run at once (default: one per CPU core, at most one per cell; on a Ray
        cluster, its CPUs); with the ``local`` executor, 1 runs them in this process.
    reporter
        Receives a ``cells`` stage (one unit per cell run, with the cells done, running and
        failed) and a ``divergence`` stage.
    reference
        The aligner the others are compared against, paired
        (:func:`~dadyn.compare.plan.reference_aligner`: None is ``none`` when compared).
    executor, executor_params
        The ``executors`` plugin that runs the cells (``local``, ``ray``) and its parameters
        (``ray``: ``address``); refused before any cell runs when it cannot be used.
    score_against
        The yardstick (:data:`~dadyn.evaluate.YARDSTICKS`) that the markdown, the best
        combination, the paired table's markdown, the sensitivity tables and the selection
        scores' ρ rank by; the CSVs hold every yardstick the cells scored.

    Returns
    -------
    CompareResult
        Per-cell status (skipped, ran, rerun or failed, with the error; a failed cell's
        traceback is in its folder), the table, the divergences, the best combination, the
        files written and the paired differences.
    """
    _check_cells(cells, workers)
    check_yardstick(score_against)
    ref = reference_aligner(reference, [c.aligner for c in cells])
    runner = create_executor(executor, executor_params, workers=workers)
    reporter = reporter or NullReporter()
    out.mkdir(parents=True, exist_ok=True)
    had_results = {c.key for c in cells if cell_folder(out, c.key).results_json.exists()}
    outcome = run_grid(CELL_SPEC, cells, out, runner, reporter)
    status, errors = _statuses(cells, outcome, had_results)
    return _analyse(out, list(cells), status, errors, ref, reporter, score_against)


def _statuses(
    cells: Sequence[Cell], outcome: GridOutcome, had_results: set[str]
) -> tuple[dict[str, CellStatus], dict[str, str]]:
    """Each cell's status (a cell run over earlier results is rerun, as is one run again
    after it finished; one that raised, or is no longer finished at the end, failed, never
    left out of the tables unsaid) and each failed cell's error."""
    errors = {
        **outcome.failed,
        **{k: f"its run folder changed after it finished: {p}" for k, p in outcome.lost.items()},
    }
    status: dict[str, CellStatus] = {}
    for cell in cells:
        key = cell.key
        if key in errors:
            status[key] = "failed"
        elif key in outcome.rerun or (key in outcome.ran and key in had_results):
            status[key] = "rerun"
        else:
            status[key] = "ran" if key in outcome.ran else "skipped"
    return status, errors


def _analyse(
    out: Path,
    cells: list[Cell],
    status: dict[str, CellStatus],
    errors: dict[str, str],
    ref: str | None,
    reporter: Reporter,
    yardstick: str = "labels",
) -> CompareResult:
    """Analyse the finished cells and write every output of the comparison, ranked against
    ``yardstick``."""
    finished = [c for c in cells if status[c.key] != "failed"]
    table = summary_table(out, finished)
    if finished:
        require_yardstick(yardsticks_of(table, "_mean"), yardstick, what="the comparison's cells")
    paired = paired_table(out, finished, ref)
    best = best_combination(table, paired, ref, yardstick)
    divergence = divergence_table(out, finished, reporter=reporter)
    sensitivity = sensitivity_table(out, finished, yardstick)
    selection = selection_table(out, finished, reporter=reporter)
    ranks = selection_ranks(selection, yardstick)
    files = report.write_outputs(
        out, cells, status, table, best, divergence, paired, sensitivity, yardstick
    )
    files += report.write_selection(out, selection, ranks, yardstick)
    return CompareResult(
        out, cells, status, errors, table, divergence, best, files, paired,
        sensitivity, selection, ranks,
    )  # fmt: skip


CELL_SPEC = GridSpec(
    stage="cells",
    job=_cell_job,
    required=(*RunFolder.RESULT_FILES, RunFolder.SELECTION_INPUTS),
    record=RunFolder.MANIFEST,
    config_key="config",
    provenance=_plugins_problem,
    batch=_batch,
    figures=_zero_shot_rmse,
)
"""A compare cell: a whole run folder (:func:`~dadyn.report.run_folder.write_run`, not
rendered) and its selection inputs, its config and plugins in its manifest."""
