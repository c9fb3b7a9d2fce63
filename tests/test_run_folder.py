"""RunFolder: the one owner of a run folder's file names, and of whether a folder is finished
(complete, incomplete, tampered)."""

from __future__ import annotations

import errno
import json
from pathlib import Path

import pytest

from dadyn import integrity
from dadyn.integrity import write_marker
from dadyn.run_folder import RunFolder


def _written(folder: Path) -> RunFolder:
    """A folder holding the report's required files and a plot, marked complete as
    :func:`~dadyn.report.run_folder.write_run` marks it (plots not hashed)."""
    run = RunFolder(folder)
    folder.mkdir()
    for i, name in enumerate(RunFolder.REQUIRED_FILES):
        (folder / name).write_text(f"content {i}\n")
    run.plots_dir.mkdir()
    (run.plots_dir / "errors.png").write_bytes(b"png")
    write_marker(folder, unhashed=RunFolder.RENDERED)
    return run


def test_the_paths_are_the_names_in_the_folder(tmp_path: Path) -> None:
    run = RunFolder(tmp_path)
    assert run.results_csv == tmp_path / "results.csv"
    assert run.manifest == tmp_path / "manifest.json"
    assert run.complete_marker == tmp_path / "complete.json"
    assert run.plots_dir == tmp_path / "plots"
    assert run.checkpoints == tmp_path / "checkpoints"
    assert run.traceback == tmp_path / "traceback.txt"
    assert set(RunFolder.REQUIRED_FILES) < set(RunFolder.RESULT_FILES)
    assert RunFolder.WEIGHTS in RunFolder.RESULT_FILES
    assert RunFolder.WEIGHTS not in RunFolder.REQUIRED_FILES
    assert not set(RunFolder.RENDERED) & set(RunFolder.RESULT_FILES)


def test_a_complete_folder_has_no_problem(tmp_path: Path) -> None:
    run = _written(tmp_path / "run")
    assert run.is_complete()
    assert run.problem(RunFolder.REQUIRED_FILES) is None
    assert run.missing(RunFolder.RESULT_FILES) == [
        "results_per_recording.csv",
        "results.md",
        "weights.pt",
    ]


def test_a_rendered_file_may_change(tmp_path: Path) -> None:
    run = _written(tmp_path / "run")
    (run.plots_dir / "errors.png").write_bytes(b"drawn again")
    assert run.problem(RunFolder.REQUIRED_FILES) is None


def test_an_incomplete_folder_is_not_finished(tmp_path: Path) -> None:
    run = _written(tmp_path / "run")
    run.complete_marker.unlink()
    assert not run.is_complete()
    assert run.problem() == f"{run.path} has no complete.json"
    missing = RunFolder(tmp_path / "nowhere")
    assert not missing.is_complete()
    assert missing.problem() == f"{missing.path} is missing"


@pytest.mark.parametrize(
    ("tamper", "message"),
    [
        (
            lambda r: r.results_csv.write_text("model\nedited\n"),
            "{csv} changed since it was written",
        ),
        (lambda r: r.results_csv.unlink(), "{csv} is missing"),
        (lambda r: r.complete_marker.write_text("[1,"), "{marker} cannot be read"),
    ],
)
def test_a_tampered_folder_says_what_changed(tmp_path: Path, tamper, message: str) -> None:
    run = _written(tmp_path / "run")
    tamper(run)
    assert run.is_complete()
    assert run.problem(RunFolder.REQUIRED_FILES) == message.format(
        csv=run.results_csv, marker=run.complete_marker
    )


def test_a_required_file_the_marker_does_not_vouch_for(tmp_path: Path) -> None:
    run = _written(tmp_path / "run")
    assert run.problem(RunFolder.RESULT_FILES) == (
        f"{run.complete_marker} does not vouch for results_per_recording.csv"
    )


def test_an_unreadable_file_is_a_problem_not_a_crash(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    run = _written(tmp_path / "run")

    def refused(path: Path) -> str:
        raise PermissionError(errno.EACCES, "Permission denied", str(path))

    monkeypatch.setattr(integrity, "sha256_file", refused)
    first = sorted(RunFolder.REQUIRED_FILES)[0]
    assert run.problem() == f"{run.path / first} cannot be read (Permission denied)"


def test_the_marker_lists_the_rendered_files_without_their_hashes(tmp_path: Path) -> None:
    run = _written(tmp_path / "run")
    marker = json.loads(run.complete_marker.read_text())
    assert "plots/errors.png" in marker["files"]
    assert set(marker["sha256"]) == set(RunFolder.REQUIRED_FILES)
