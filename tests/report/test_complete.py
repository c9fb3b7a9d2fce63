"""The completion marker: written last, a rerun into an unfinished folder needs no --force,
and Ctrl-C while writing says what it left."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

import dadyn.experiment
import dadyn.report.run_folder
from dadyn.cli import app
from dadyn.data.dataset import TransferDataset
from dadyn.experiment import Results
from dadyn.report.run_folder import write_run
from dadyn.run_folder import RunFolder

pytestmark = pytest.mark.slow
"""Every test here writes a run trained by the session fixtures (or the CLI around it)."""

runner = CliRunner()


def test_the_marker_lists_every_file_and_is_written_last(written_run: Path) -> None:
    marker = RunFolder(written_run).complete_marker
    files = sorted(
        str(p.relative_to(written_run))
        for p in written_run.rglob("*")
        if p.is_file() and p != marker
    )
    assert json.loads(marker.read_text())["files"] == files
    assert {*RunFolder.RESULT_FILES, "report.md", "report.html"} <= set(files)
    newest = max((written_run / f).stat().st_mtime_ns for f in files)
    assert marker.stat().st_mtime_ns >= newest


def test_an_unfinished_folder_is_rewritten_a_complete_one_refused(
    toy_results: Results, tmp_path: Path
) -> None:
    out = write_run(toy_results, tmp_path / "run")
    RunFolder(out).complete_marker.unlink()
    (out / "results.csv").write_text("half a file")
    write_run(toy_results, out)
    assert RunFolder(out).is_complete()
    assert (out / "results.csv").read_text() == toy_results.table.to_csv(index=False)
    with pytest.raises(FileExistsError, match="pass --force to overwrite"):
        write_run(toy_results, out)
    write_run(toy_results, out, force=True)
    assert RunFolder(out).is_complete()


def test_ctrl_c_while_writing_leaves_an_unfinished_folder_a_rerun_rewrites(
    toy_data: TransferDataset,
    toy_results: Results,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(dadyn.experiment, "load_dataset", lambda *a, **k: toy_data)
    monkeypatch.setattr(dadyn.experiment, "run_experiment", lambda *a, **k: toy_results)
    monkeypatch.setattr(dadyn.report.run_folder, "render_report", interrupted)
    out = tmp_path / "run"
    args = ["run", "--out", str(out), "--quiet", "--epochs", "1"]
    res = runner.invoke(app, args)
    assert res.exit_code == 130
    assert res.stderr == (
        f"interrupted while writing {out}; the folder is unfinished (no {RunFolder.COMPLETE}), "
        "and the same command rewrites it without --force\n"
    )
    assert (out / "results.json").is_file() and not RunFolder(out).is_complete()
    monkeypatch.undo()
    monkeypatch.setattr(dadyn.experiment, "load_dataset", lambda *a, **k: toy_data)
    monkeypatch.setattr(dadyn.experiment, "run_experiment", lambda *a, **k: toy_results)
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert RunFolder(out).is_complete()
    res = runner.invoke(app, args)
    assert res.exit_code == 1
    assert res.stderr == (
        f"error: {out} already holds the results of this configuration; --out NEW_FOLDER "
        "keeps them and writes elsewhere, --force retrains and overwrites them\n"
    )
