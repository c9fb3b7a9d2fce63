"""The grid runner of ``dadyn compare`` and ``dadyn curve``: one completion rule, one loop.

A grid is a list of cells, each a resolved config whose key names its folder,
``<out>/cells/<key>`` (:func:`cell_folder`). A :class:`GridSpec` says what a cell's job
writes there and where it records the config it ran under; :func:`run_grid` then

1. skips every finished cell (:func:`cell_problem`, the one completion rule: the folder's
   completion marker and every file it vouches for, the required ones among them, unchanged
   (:meth:`~dadyn.run_folder.RunFolder.problem`); what the spec checks of their content; the
   recorded config the cell's; with ``provenance``, the plugins it ran with those it would
   use now), saying, as one :class:`~dadyn.integrity.CellChangedWarning`, why a cell whose
   marker is there runs again;
2. runs the others on the executor plugin as one progress stage;
3. checks every cell counted as done again, and runs those no longer finished once more
   (a folder removed while the grid ran), each with a warning;
4. reports the cells that raised, and those still not finished, in :class:`GridOutcome`.

A job writes its files atomically (:mod:`dadyn.atomic`) and its completion marker last, so
that an interrupted job leaves a folder the next run rewrites.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, TypeVar

from dadyn.execution.executor import Executor, Tally
from dadyn.integrity import warn_changed
from dadyn.progress import Reporter
from dadyn.run_folder import RunFolder

__all__ = [
    "CELLS_DIR",
    "GridCell",
    "GridOutcome",
    "GridSpec",
    "cell_folder",
    "cell_problem",
    "run_grid",
]

CELLS_DIR = "cells"
"""The folder of a grid's cells in its output folder."""


class GridCell(Protocol):
    """What the runner needs of a cell: its key (its folder's name) and resolved config."""

    @property
    def key(self) -> str: ...

    def config_json(self) -> dict[str, Any]: ...


C = TypeVar("C", bound=GridCell)

Provenance = Callable[[dict[str, Any], dict[str, Any]], str | None]
"""``provenance(record, config)``: why the plugins a cell's ``record`` says it ran with are
not those its ``config`` names now (another version or module), or None."""


def _no_batch(_todo: Sequence[Any]) -> AbstractContextManager[tuple[Any, ...]]:
    """No context around a batch, and nothing passed to its jobs after the folder."""
    return contextlib.nullcontext(())


@dataclass(frozen=True)
class GridSpec:
    """What a grid's cells run and what a finished one holds.

    Attributes
    ----------
    stage
        The progress stage the cells run as (``cells``, ``curve``).
    job
        The module-level function a cell runs as, ``job(config_json, folder, *extra)``
        (picklable, for another process or machine): it writes the cell's files into
        ``folder``, its completion marker last.
    required
        The files a finished cell's marker must vouch for.
    record
        The file of the folder that records the config the cell ran under (JSON).
    config_key
        The key of the config in ``record``; None: ``record`` is the config.
    content
        What else a finished cell's files must satisfy (its table is one of numbers): why
        not, or None.
    provenance
        With it, a cell whose plugins changed since it ran is not finished (it reruns with
        a warning line): :data:`Provenance`, of ``record``.
    batch
        A context around each batch of cells the executor runs, given the batch; what it
        yields is passed to every job of the batch after the folder (``extra``).
    figures
        More figures for the progress line of a cell that ended without an error.
    """

    stage: str
    job: Callable[..., Any]
    required: tuple[str, ...]
    record: str
    config_key: str | None = None
    content: Callable[[RunFolder], str | None] | None = None
    provenance: Provenance | None = None
    batch: Callable[[Sequence[Any]], AbstractContextManager[tuple[Any, ...]]] = _no_batch
    figures: Callable[[RunFolder], dict[str, float]] | None = None


@dataclass
class GridOutcome:
    """What a grid run did, by cell key."""

    skipped: list[str] = field(default_factory=list)
    """Finished before anything ran."""
    ran: list[str] = field(default_factory=list)
    """Not finished before, run."""
    rerun: list[str] = field(default_factory=list)
    """Counted as done, no longer finished after the first batch, run again."""
    failed: dict[str, str] = field(default_factory=dict)
    """The cells that raised: ``"<Type>: <message>"``."""
    lost: dict[str, str] = field(default_factory=dict)
    """The cells counted as done that are still not finished at the end: why."""


def cell_folder(out: Path, key: str) -> RunFolder:
    """The folder of cell ``key`` in the grid's output folder ``out``."""
    return RunFolder(out / CELLS_DIR / key)


def _files_problem(spec: GridSpec, folder: RunFolder) -> str | None:
    problem = folder.problem(spec.required)
    if problem is None and spec.content is not None:
        return spec.content(folder)
    return problem


def _recorded(spec: GridSpec, folder: RunFolder, cell: GridCell) -> tuple[str | None, bool]:
    """Why the folder's record is not the cell's config (None when it is), and whether it
    was read and holds the cell's config."""
    path = folder.path / spec.record
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return f"{path} cannot be read", False
    config = record.get(spec.config_key) if isinstance(record, dict) and spec.config_key else record
    if not isinstance(record, dict) or config != cell.config_json():
        return f"{path} holds another config", False
    if spec.provenance is None:
        return None, True
    return spec.provenance(record, cell.config_json()), True


def cell_problem(spec: GridSpec, out: Path, cell: GridCell) -> str | None:
    """Why ``cell`` is not finished under ``out``, in words (None when it is): its files
    unchanged since written and as ``spec.content`` wants them, the config it ran under the
    cell's and, with ``spec.provenance``, its plugins those it would use now."""
    folder = cell_folder(out, cell.key)
    return _files_problem(spec, folder) or _recorded(spec, folder, cell)[0]


def _damage(spec: GridSpec, folder: RunFolder, cell: GridCell) -> str | None:
    """What changed in a folder with a completion marker that is not finished: its files,
    or its plugins (a config change is no damage, and says nothing)."""
    if not folder.is_complete():
        return None
    problem = _files_problem(spec, folder)
    if problem is not None:
        return problem
    why, same_config = _recorded(spec, folder, cell)
    return why if same_config else None


def _pending(spec: GridSpec, out: Path, cells: Sequence[C]) -> list[C]:
    """The cells not finished, a warning said for each whose finished folder changed."""
    todo = []
    for cell in cells:
        if cell_problem(spec, out, cell) is None:
            continue
        changed = _damage(spec, cell_folder(out, cell.key), cell)
        if changed is not None:
            warn_changed(cell.key, changed)
        todo.append(cell)
    return todo


def _run_cells(
    todo: Sequence[C],
    spec: GridSpec,
    out: Path,
    executor: Executor,
    reporter: Reporter,
    failed: dict[str, str],
) -> None:
    """Run ``todo`` on the started ``executor`` as one ``spec.stage`` stage, each cell that
    raises recorded in ``failed``."""
    tally = Tally(len(todo), executor.slots(len(todo)))

    def ended(index: int, outcome: Any) -> None:
        key = todo[index].key
        if isinstance(outcome, BaseException):
            failed[key] = f"{type(outcome).__name__}: {outcome}"
            reporter.advance(spec.stage, tally.end(False))
            return
        more = spec.figures(cell_folder(out, key)) if spec.figures is not None else {}
        reporter.advance(spec.stage, {**tally.end(True), **more})

    with spec.batch(todo) as extra:
        reporter.start(spec.stage, len(todo))
        jobs = [(c.config_json(), str(cell_folder(out, c.key).path), *extra) for c in todo]
        if jobs:
            executor.run(spec.job, jobs, ended)
        reporter.end(spec.stage)


def _lost(
    spec: GridSpec, out: Path, cells: Sequence[C], failed: dict[str, str]
) -> list[tuple[C, str]]:
    """The cells counted as done (not failed) that are no longer finished, each with why."""
    found = ((c, cell_problem(spec, out, c)) for c in cells if c.key not in failed)
    return [(c, p) for c, p in found if p is not None]


def run_grid(
    spec: GridSpec,
    cells: Sequence[C],
    out: Path,
    executor: Executor,
    reporter: Reporter,
) -> GridOutcome:
    """Run the cells of ``cells`` not finished under ``out`` on ``executor`` (started only
    when a cell runs), then those no longer finished once more; what each cell came to.

    A cell that raises is recorded and the others go on; the executor's refusal to start
    (:class:`~dadyn.execution.ExecutorError`) propagates before any cell runs.
    """
    todo = _pending(spec, out, cells)
    outcome = GridOutcome(ran=[c.key for c in todo])
    outcome.skipped = [c.key for c in cells if c.key not in set(outcome.ran)]
    with contextlib.ExitStack() as stack:
        if todo:
            stack.enter_context(executor)
        _run_cells(todo, spec, out, executor, reporter, outcome.failed)
        lost = _lost(spec, out, cells, outcome.failed)
        if lost:
            if not todo:
                stack.enter_context(executor)
            for cell, problem in lost:
                warn_changed(cell.key, problem)
            outcome.rerun = [c.key for c, _ in lost]
            _run_cells([c for c, _ in lost], spec, out, executor, reporter, outcome.failed)
    outcome.lost = {c.key: p for c, p in _lost(spec, out, cells, outcome.failed)}
    return outcome
