"""Executing a comparison: run the planned cells that are not finished, then analyse and write.

A cell whose results are on disk under the same resolved config is skipped; a cell whose
manifest holds another config is rerun, never reused. An ``executors`` plugin runs the cells
(:mod:`dadyn.execution`): by default ``local``, in separate processes (spawned, one torch
thread each) when more than one worker is asked for, else in this process.
"""

from __future__ import annotations

import contextlib
import json
import time
import traceback
import uuid
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import pandas as pd

from dadyn.checkpoint import CHECKPOINT_DIR
from dadyn.compare import outputs as report
from dadyn.compare.analyse import (
    ZERO_SHOT,
    best_combination,
    divergence_table,
    paired_table,
    summary_table,
)
from dadyn.compare.plan import Cell, CompareError, cell_dir, reference_aligner
from dadyn.compare.selection import (
    SELECTION_FILE,
    selection_ranks,
    selection_table,
    write_selection_inputs,
)
from dadyn.compare.sensitivity import sensitivity_table
from dadyn.data.dataset import TransferDataset
from dadyn.evaluate import check_yardstick, require_yardstick, yardsticks_of
from dadyn.execution import DEFAULT_EXECUTOR, Executor, Tally, create_executor
from dadyn.experiment import ExperimentConfig, load_dataset, run_experiment
from dadyn.integrity import COMPLETE_FILE, marker_problem, warn_changed
from dadyn.progress import NullReporter, Reporter
from dadyn.report.manifest import plugins_changed, plugins_used
from dadyn.report.run_folder import RESULT_FILES, write_run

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


def _files_problem(out: Path, cell: Cell) -> str | None:
    """Why the cell's folder is not complete with unchanged files (None when it is): its
    completion marker and every file it vouches for, each result file and the selection
    inputs among them (:func:`~dadyn.integrity.marker_problem`)."""
    return marker_problem(cell_dir(out, cell), (*RESULT_FILES, SELECTION_FILE))


def finished_problem(out: Path, cell: Cell) -> str | None:
    """Why the cell's run folder does not hold a complete run written under its config, in
    words (None when it does): its files unchanged since written, and the manifest's config
    the cell's."""
    problem = _files_problem(out, cell)
    if problem is not None:
        return problem
    manifest_file = cell_dir(out, cell) / "manifest.json"
    try:
        manifest = json.loads(manifest_file.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return f"{manifest_file} cannot be read"
    if not isinstance(manifest, dict) or manifest.get("config") != cell.config_json():
        return f"{manifest_file} holds another config"
    return _plugins_problem(manifest, cell)


def _plugins_problem(manifest: dict[str, Any], cell: Cell) -> str | None:
    """Why the cell's plugins are not those it ran with (another version or module), or
    None: the cell's fingerprint is its config and its plugins."""
    return plugins_changed(manifest.get("plugins"), plugins_used(cell.config_json()))


def is_finished(out: Path, cell: Cell) -> bool:
    """Whether the cell's run folder holds a complete, unchanged run written under its config
    (:func:`finished_problem`)."""
    return finished_problem(out, cell) is None


TRACEBACK_FILE = "traceback.txt"
"""A failed cell's traceback, in its folder (removed when the cell next succeeds)."""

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
    raises leaves its traceback in ``folder`` (:data:`TRACEBACK_FILE`)."""
    try:
        return _train_cell(config_json, Path(folder), {} if datasets is None else datasets)
    except Exception:
        with contextlib.suppress(OSError):
            Path(folder).mkdir(parents=True, exist_ok=True)
            Path(folder, TRACEBACK_FILE).write_text(traceback.format_exc())
        raise


def _cell_job(config_json: dict[str, Any], folder: str, run: str) -> float:
    """One cell as an executor's job: :func:`_run_cell` on this process's datasets of the
    comparison ``run``."""
    return _run_cell(config_json, folder, _worker_datasets(run))


def _train_cell(
    config_json: dict[str, Any], folder: Path, datasets: dict[str, TransferDataset]
) -> float:
    config = ExperimentConfig.model_validate(config_json)
    key = _data_key(config)
    if key not in datasets:
        datasets[key] = load_dataset(config)
    started = time.perf_counter()
    results = run_experiment(config, data=datasets[key], checkpoint_dir=folder / CHECKPOINT_DIR)
    wall = time.perf_counter() - started
    (folder / COMPLETE_FILE).unlink(missing_ok=True)
    (folder / TRACEBACK_FILE).unlink(missing_ok=True)
    write_selection_inputs(results.selection_inputs, folder)
    write_run(results, folder, force=True, wall_time=wall, render=False)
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


def _run_cells(
    todo: Sequence[Cell],
    out: Path,
    executor: Executor,
    datasets: dict[str, TransferDataset],
    done: Callable[[Cell, BaseException | None], None],
) -> None:
    """Run ``todo`` on ``executor`` (a cell run in this process reads ``datasets``), calling
    ``done(cell, error or None)`` as each cell ends."""
    run = uuid.uuid4().hex
    _WORKER_DATA.clear()
    _WORKER_DATA[run] = datasets
    jobs = [(c.config_json(), str(cell_dir(out, c)), run) for c in todo]

    def ended(index: int, outcome: Any) -> None:
        done(todo[index], outcome if isinstance(outcome, BaseException) else None)

    try:
        executor.run(_cell_job, jobs, ended)
    finally:
        _WORKER_DATA.clear()


def _zero_shot_rmse(out: Path, cell: Cell) -> dict[str, float]:
    """The cell's zero-shot RMSE vx for the progress line (none when its table cannot be
    read: the check after the last cell reports that)."""
    try:
        table = pd.read_csv(cell_dir(out, cell) / "results.csv")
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
    status, todo = _plan_status(out, cells)
    errors: dict[str, str] = {}
    with contextlib.ExitStack() as stack:
        if todo:
            stack.enter_context(runner)
            _execute(todo, out, runner, reporter, status, errors)
        else:
            reporter.start("cells", 0)
            reporter.end("cells")
        lost = _lost(out, cells, status)
        if lost:
            if not todo:
                stack.enter_context(runner)
            for cell, problem in lost:
                warn_changed(cell.key, problem)
                status[cell.key] = "rerun"
            _execute([c for c, _ in lost], out, runner, reporter, status, errors)
    return _analyse(out, list(cells), status, errors, ref, reporter, score_against)


def _plugins_changed(folder: Path, cell: Cell) -> str | None:
    """:func:`_plugins_problem` of a complete cell whose manifest holds its config."""
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(manifest, dict) or manifest.get("config") != cell.config_json():
        return None
    return _plugins_problem(manifest, cell)


def _plan_status(out: Path, cells: Sequence[Cell]) -> tuple[dict[str, CellStatus], list[Cell]]:
    """Each cell's status before any runs (skipped when finished, else ran or rerun) and the
    cells to run; a finished cell whose files changed or vanished (not one whose config
    changed) is said, as one :class:`~dadyn.integrity.CellChangedWarning`, to run again."""
    status: dict[str, CellStatus] = {}
    todo: list[Cell] = []
    for cell in cells:
        folder = cell_dir(out, cell)
        if finished_problem(out, cell) is None:
            status[cell.key] = "skipped"
            continue
        changed = _files_problem(out, cell) or _plugins_changed(folder, cell)
        if changed is not None and (folder / COMPLETE_FILE).is_file():
            warn_changed(cell.key, changed)
        todo.append(cell)
        status[cell.key] = "rerun" if (folder / "results.json").exists() else "ran"
    return status, todo


def _execute(
    todo: Sequence[Cell],
    out: Path,
    runner: Executor,
    reporter: Reporter,
    status: dict[str, CellStatus],
    errors: dict[str, str],
) -> None:
    """Run ``todo`` on the started ``runner`` as one ``cells`` stage, recording each failure
    in ``status`` and ``errors``."""
    tally = Tally(len(todo), runner.slots(len(todo)))

    def done(cell: Cell, exc: BaseException | None) -> None:
        if exc is not None:
            status[cell.key] = "failed"
            errors[cell.key] = f"{type(exc).__name__}: {exc}"
            reporter.advance("cells", tally.end(False))
        else:
            errors.pop(cell.key, None)
            reporter.advance("cells", {**tally.end(True), **_zero_shot_rmse(out, cell)})

    datasets = _load_datasets(todo)
    reporter.start("cells", len(todo))
    _run_cells(todo, out, runner, datasets, done)
    reporter.end("cells")


def _lost(
    out: Path, cells: Sequence[Cell], status: dict[str, CellStatus]
) -> list[tuple[Cell, str]]:
    """The cells counted as done (skipped, ran or rerun) that are no longer finished, each
    with why."""
    lost = []
    for cell in cells:
        if status[cell.key] != "failed":
            problem = finished_problem(out, cell)
            if problem is not None:
                lost.append((cell, problem))
    return lost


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
    ``yardstick``; a cell counted as done that is no longer finished is failed, never left
    out of the tables unsaid."""
    for cell, problem in _lost(out, cells, status):
        status[cell.key] = "failed"
        errors[cell.key] = f"its run folder changed after it finished: {problem}"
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
