"""What a comparison reads back is what its cells wrote: an edited number in a finished cell's
``results.csv`` is rerun (never reaching ``compare.csv``), and a cell whose folder vanishes
while the grid runs is rerun once, else reported failed with a non-zero exit."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

import dadyn.execution.grid as execute
from dadyn.cli import app
from dadyn.integrity import COMPLETE_FILE, marker_problem, write_marker
from dadyn.run_folder import RunFolder
from tests.compare.toy import compare_args, runner

pytestmark = pytest.mark.slow
"""Every test reruns cells of the shared comparison."""

VICTIM = "none-cnn-seed0"


def _copy(compared, tmp_path: Path) -> Path:
    out = tmp_path / "cmp"
    shutil.copytree(compared[0], out)
    return out


def _compare(data_dirs, out: Path) -> Any:
    return runner.invoke(app, compare_args(data_dirs, out), env={"COLUMNS": "200"})


def test_the_marker_and_manifest_hold_each_files_sha256(compared) -> None:
    import hashlib

    folder = compared[0] / "cells" / VICTIM
    marker = json.loads((folder / COMPLETE_FILE).read_text())
    assert "results.csv" in marker["sha256"] and "report.html" not in marker["sha256"]
    for name, digest in marker["sha256"].items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == digest, name
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["sha256"]["results.csv"] == marker["sha256"]["results.csv"]
    assert marker_problem(folder) is None


def test_an_edited_number_in_a_finished_cell_is_rerun_not_read(
    compared, data_dirs, tmp_path: Path
) -> None:
    out = _copy(compared, tmp_path)
    results = out / "cells" / VICTIM / "results.csv"
    table = pd.read_csv(results)
    table.loc[0, "rmse_vx"] = 0.0001
    table.to_csv(results, index=False)
    res = _compare(data_dirs, out)
    assert res.exit_code == 0, res.output
    assert res.stderr.strip().splitlines() == [
        f"warning: cell {VICTIM} runs again: {results} changed since it was written"
    ]
    assert "cells: 0 run, 1 rerun (config changed or incomplete), 3 skipped" in res.stdout
    assert (out / "compare.csv").read_bytes() == (compared[0] / "compare.csv").read_bytes()
    assert results.read_bytes() == (compared[0] / "cells" / VICTIM / "results.csv").read_bytes()


def test_a_cell_of_another_config_is_rerun_without_a_warning(
    compared, data_dirs, tmp_path: Path
) -> None:
    """A config change is no damage: the summary counts the cell as rerun, nothing more."""
    out = _copy(compared, tmp_path)
    folder = out / "cells" / VICTIM
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["config"]["train"]["lr"] = 0.5
    (folder / "manifest.json").write_text(json.dumps(manifest))
    write_marker(folder, unhashed=RunFolder.RENDERED)
    res = _compare(data_dirs, out)
    assert res.exit_code == 0, res.output
    assert res.stderr == ""
    assert "cells: 0 run, 1 rerun (config changed or incomplete), 3 skipped" in res.stdout


def _vanishing(monkeypatch: pytest.MonkeyPatch, out: Path, times: int) -> list[int]:
    """Delete the finished cell :data:`VICTIM`'s folder after each of the first ``times``
    batches of cells the executor runs (as a user's ``rm -r`` while the grid runs would)."""
    calls: list[int] = []
    run_cells = execute._run_cells

    def run_then_delete(*args: Any, **kwargs: Any) -> None:
        run_cells(*args, **kwargs)
        calls.append(len(args[0]))
        if len(calls) <= times:
            shutil.rmtree(out / "cells" / VICTIM)

    monkeypatch.setattr(execute, "_run_cells", run_then_delete)
    return calls


def test_a_cell_deleted_while_the_grid_runs_is_rerun_once(
    compared, data_dirs, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The hostile trial's case: a finished cell's folder removed while the others ran gave
    exit 0, ``0 failed``, and the aligner missing from every table."""
    out = _copy(compared, tmp_path)
    (out / "cells" / "mmd-cnn-seed1" / COMPLETE_FILE).unlink()
    calls = _vanishing(monkeypatch, out, times=1)
    res = _compare(data_dirs, out)
    assert res.exit_code == 0, res.output
    assert calls == [1, 1]
    assert res.stderr.strip().splitlines() == [
        f"warning: cell {VICTIM} runs again: {out / 'cells' / VICTIM} is missing"
    ]
    assert "cells: 0 run, 2 rerun (config changed or incomplete), 2 skipped" in res.stdout
    assert (out / "compare.csv").read_bytes() == (compared[0] / "compare.csv").read_bytes()


def test_a_cell_that_keeps_vanishing_is_reported_failed(
    compared, data_dirs, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = _copy(compared, tmp_path)
    (out / "cells" / "mmd-cnn-seed1" / COMPLETE_FILE).unlink()
    _vanishing(monkeypatch, out, times=2)
    res = _compare(data_dirs, out)
    assert res.exit_code == 1, res.output
    missing = out / "cells" / VICTIM
    assert res.stderr.strip().splitlines() == [
        f"warning: cell {VICTIM} runs again: {missing} is missing",
        f"error: cell {VICTIM} failed: its run folder changed after it finished: {missing} "
        "is missing",
    ]
    assert (
        "cells: 0 run, 1 rerun (config changed or incomplete), 2 skipped (finished), 1 failed"
        in res.stdout
    )
    payload = json.loads((out / "compare.json").read_text())
    assert {c["key"]: c["status"] for c in payload["cells"]}[VICTIM] == "failed"
    table = pd.read_csv(out / "compare.csv")
    assert set(table["aligner"]) == {"mmd", "none"}


def test_a_cell_made_with_another_plugin_version_is_rerun_with_a_line(
    compared, data_dirs, tmp_path: Path
) -> None:
    """A cell's fingerprint is its config and its plugins: after a plugin upgrade the cell
    runs again, and says why."""
    out = _copy(compared, tmp_path)
    folder = out / "cells" / VICTIM
    manifest = json.loads((folder / "manifest.json").read_text())
    installed = manifest["plugins"]["aligner"]["version"]
    manifest["plugins"]["aligner"]["version"] = "0.0.1"
    (folder / "manifest.json").write_text(json.dumps(manifest))
    write_marker(folder, unhashed=RunFolder.RENDERED)
    res = _compare(data_dirs, out)
    assert res.exit_code == 0, res.output
    assert res.stderr.strip().splitlines() == [
        f"warning: cell {VICTIM} runs again: the plugins changed since it ran: aligner none "
        f"0.0.1 → {installed}"
    ]
    assert "cells: 0 run, 1 rerun (config changed or incomplete), 3 skipped" in res.stdout
    rerun = json.loads((folder / "manifest.json").read_text())
    assert rerun["plugins"]["aligner"]["version"] == installed
