"""The grid runner of compare and curve on a toy cell through the ``local`` executor: a
finished cell is skipped, a changed, reconfigured or re-pluginned one rerun (with a line only
for damage and plugins), a cell that raises is recorded while the others finish, and a cell
that vanishes while the grid runs is rerun once, else reported lost."""

from __future__ import annotations

import json
import shutil
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from unittest.mock import Mock, call

import pytest

import dadyn.execution.grid as grid
from dadyn.atomic import atomic_write_text
from dadyn.execution import create_executor
from dadyn.execution.grid import GridSpec, cell_folder, cell_problem, run_grid
from dadyn.integrity import CellChangedWarning, write_marker
from dadyn.progress import NullReporter
from dadyn.run_folder import RunFolder

RUNS: list[str] = []
"""The folders the toy job ran in, in order (the ``local`` executor runs one worker's jobs in
this process)."""

INSTALLED = {"version": "1.0"}
"""The toy plugin version a job records and provenance compares with."""


@dataclass(frozen=True)
class ToyCell:
    key: str
    value: float

    def config_json(self) -> dict[str, Any]:
        return {"value": self.value}


def toy_job(config_json: dict[str, Any], folder: str) -> float:
    """Write the toy cell's table and manifest atomically, then its marker; a negative value
    raises before anything is written."""
    RUNS.append(Path(folder).name)
    run = RunFolder(Path(folder))
    run.complete_marker.unlink(missing_ok=True)
    if config_json["value"] < 0:
        raise ValueError(f"negative value {config_json['value']}")
    run.path.mkdir(parents=True, exist_ok=True)
    table = f"model,rmse_vx\ntoy,{config_json['value'] * 2}\n"
    atomic_write_text(run.results_csv, table, force=True)
    manifest = {"config": config_json, "plugins": INSTALLED["version"]}
    atomic_write_text(run.manifest, json.dumps(manifest), force=True)
    write_marker(run.path)
    return config_json["value"]


def _plugins(record: dict[str, Any], config: dict[str, Any]) -> str | None:
    now = INSTALLED["version"]
    then = record.get("plugins")
    return None if then == now else f"the plugins changed since it ran: toy {then} → {now}"


SPEC = GridSpec(
    stage="toy",
    job=toy_job,
    required=(RunFolder.RESULTS_CSV, RunFolder.MANIFEST),
    record=RunFolder.MANIFEST,
    config_key="config",
    provenance=_plugins,
)
CELLS = [ToyCell("a", 1.0), ToyCell("b", 2.0), ToyCell("c", 3.0)]


@pytest.fixture(autouse=True)
def _fresh() -> None:
    RUNS.clear()


def _run(
    out: Path, cells: list[ToyCell] = CELLS, spec: GridSpec = SPEC, reporter: Any = None
) -> tuple[grid.GridOutcome, list[str]]:
    """Run the grid; its outcome and the CellChangedWarnings said."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        executor = create_executor("local", workers=1)
        outcome = run_grid(spec, cells, out, executor, reporter or NullReporter())
    said = [str(w.message) for w in caught if issubclass(w.category, CellChangedWarning)]
    return outcome, said


def test_the_first_run_runs_every_cell_and_the_second_none(tmp_path: Path) -> None:
    first, said = _run(tmp_path)
    assert (first.ran, first.skipped, said) == (["a", "b", "c"], [], [])
    assert RUNS == ["a", "b", "c"]
    table = cell_folder(tmp_path, "b").results_csv.read_text()
    assert table == "model,rmse_vx\ntoy,4.0\n"
    assert all(cell_problem(SPEC, tmp_path, c) is None for c in CELLS)
    RUNS.clear()
    second, said = _run(tmp_path)
    assert (second.ran, second.skipped, second.rerun, said) == ([], ["a", "b", "c"], [], [])
    assert RUNS == []


def test_an_edited_file_reruns_with_a_line(tmp_path: Path) -> None:
    _run(tmp_path)
    table = cell_folder(tmp_path, "b").results_csv
    table.write_text("model,rmse_vx\ntoy,0.0001\n")
    RUNS.clear()
    outcome, said = _run(tmp_path)
    assert RUNS == ["b"] and outcome.ran == ["b"] and outcome.skipped == ["a", "c"]
    assert said == [f"cell b runs again: {table} changed since it was written"]
    assert table.read_text() == "model,rmse_vx\ntoy,4.0\n"


def test_another_config_reruns_without_a_line(tmp_path: Path) -> None:
    _run(tmp_path)
    RUNS.clear()
    changed = [CELLS[0], ToyCell("b", 5.0), CELLS[2]]
    manifest = cell_folder(tmp_path, "b").manifest
    assert cell_problem(SPEC, tmp_path, changed[1]) == f"{manifest} holds another config"
    outcome, said = _run(tmp_path, changed)
    assert (RUNS, said, outcome.ran) == (["b"], [], ["b"])
    assert cell_folder(tmp_path, "b").results_csv.read_text() == "model,rmse_vx\ntoy,10.0\n"


def test_changed_plugins_rerun_with_a_line_only_with_provenance(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _run(tmp_path)
    RUNS.clear()
    monkeypatch.setitem(INSTALLED, "version", "2.0")
    blind = GridSpec(
        stage="toy", job=toy_job, required=SPEC.required, record=SPEC.record, config_key="config"
    )
    outcome, said = _run(tmp_path, spec=blind)
    assert (outcome.skipped, said, RUNS) == (["a", "b", "c"], [], [])
    outcome, said = _run(tmp_path)
    assert RUNS == ["a", "b", "c"]
    assert said == [
        f"cell {k} runs again: the plugins changed since it ran: toy 1.0 → 2.0" for k in "abc"
    ]
    assert json.loads(cell_folder(tmp_path, "a").manifest.read_text())["plugins"] == "2.0"


def test_a_cell_that_raises_is_recorded_and_the_others_finish(tmp_path: Path) -> None:
    reporter = Mock()
    cells = [CELLS[0], ToyCell("bad", -1.0), CELLS[2]]
    outcome, _ = _run(tmp_path, cells, reporter=reporter)
    assert outcome.failed == {"bad": "ValueError: negative value -1.0"}
    assert outcome.lost == {} and outcome.ran == ["a", "bad", "c"]
    assert not cell_folder(tmp_path, "bad").path.exists()
    assert cell_problem(SPEC, tmp_path, cells[2]) is None
    assert reporter.method_calls == [
        call.start("toy", 3),
        call.advance("toy", {"done": 1, "running": 1, "failed": 0}),
        call.advance("toy", {"done": 1, "running": 1, "failed": 1}),
        call.advance("toy", {"done": 2, "running": 0, "failed": 1}),
        call.end("toy"),
    ]


def _vanishing(monkeypatch: pytest.MonkeyPatch, out: Path, times: int) -> list[int]:
    """Delete cell ``a``'s finished folder after each of the first ``times`` batches."""
    calls: list[int] = []
    run_cells = grid._run_cells

    def run_then_delete(todo: Any, *args: Any) -> None:
        run_cells(todo, *args)
        calls.append(len(todo))
        if len(calls) <= times:
            shutil.rmtree(out / "cells" / "a")

    monkeypatch.setattr(grid, "_run_cells", run_then_delete)
    return calls


def test_a_cell_deleted_while_the_grid_runs_is_rerun_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _run(tmp_path)
    cell_folder(tmp_path, "c").complete_marker.unlink()
    RUNS.clear()
    calls = _vanishing(monkeypatch, tmp_path, times=1)
    outcome, said = _run(tmp_path)
    assert calls == [1, 1] and RUNS == ["c", "a"]
    assert (outcome.ran, outcome.rerun, outcome.lost) == (["c"], ["a"], {})
    assert said == [f"cell a runs again: {tmp_path / 'cells' / 'a'} is missing"]


def test_a_cell_that_keeps_vanishing_is_lost(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _run(tmp_path)
    calls = _vanishing(monkeypatch, tmp_path, times=2)
    outcome, _ = _run(tmp_path)
    assert calls == [0, 1]
    assert outcome.lost == {"a": f"{tmp_path / 'cells' / 'a'} is missing"}
    assert outcome.failed == {}


def test_content_is_checked_after_the_marker(tmp_path: Path) -> None:
    def no_tiny(folder: RunFolder) -> str | None:
        tiny = "0.0001" in folder.results_csv.read_text()
        return f"{folder.results_csv} holds a tiny number" if tiny else None

    strict = GridSpec(
        stage="toy",
        job=toy_job,
        required=SPEC.required,
        record=SPEC.record,
        config_key="config",
        content=no_tiny,
    )
    _run(tmp_path, spec=strict)
    table = cell_folder(tmp_path, "a").results_csv
    table.write_text("model,rmse_vx\ntoy,0.0001\n")
    write_marker(table.parent)
    RUNS.clear()
    outcome, said = _run(tmp_path, spec=strict)
    assert RUNS == outcome.ran == ["a"]
    assert said == [f"cell a runs again: {table} holds a tiny number"]
