"""Every failure of a command is one line: output folders checked and locked before any work,
failed file operations with their path and fix, Ctrl-C with where it stopped."""

from __future__ import annotations

import errno
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from typer.testing import CliRunner

import dadyn.experiment
from dadyn.atomic import LOCK_FILE, output_lock
from dadyn.cli import app
from dadyn.cli.errors import INTERNAL_EXIT
from dadyn.cli.progress import RichReporter
from dadyn.data.dataset import TransferDataset
from dadyn.experiment.rows import SupervisedRow
from dadyn.run_folder import RunFolder

runner = CliRunner()


def _never_trains(*args: object, **kwargs: object) -> None:
    raise AssertionError("training started although the output folder is unusable")


@pytest.fixture
def no_training(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(dadyn.experiment, "load_dataset", _never_trains)
    monkeypatch.setattr(dadyn.experiment, "run_experiment", _never_trains)


@pytest.fixture
def toy_run(monkeypatch: pytest.MonkeyPatch, toy_data: TransferDataset) -> pytest.MonkeyPatch:
    """``dadyn run`` loads the toy robots' data instead of simulating."""
    monkeypatch.setattr(dadyn.experiment, "load_dataset", lambda *a, **k: toy_data)
    return monkeypatch


@pytest.fixture
def other_process() -> Iterator[int]:
    """The pid of a live process that is not this one."""
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        yield proc.pid
    finally:
        proc.kill()
        proc.wait()


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def _locked(folder: Path, pid: int) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / LOCK_FILE).write_text(f"{pid}\n")
    return folder


def _run(out: Path, *extra: str):
    return runner.invoke(app, ["run", "--out", str(out), "--quiet", "--epochs", "1", *extra])


def _in_use(folder: Path, pid: int, what: str = "--out") -> str:
    return (
        f"error: {folder} is in use by another dadyn process (pid {pid}); wait for it to "
        f"finish or use another folder for {what} (if pid {pid} is no dadyn process, remove "
        f"{folder / LOCK_FILE})\n"
    )


def test_run_refuses_an_out_that_is_a_file(tmp_path: Path, no_training) -> None:
    (tmp_path / "taken").write_text("not a folder")
    res = _run(tmp_path / "taken")
    assert res.exit_code == 1
    assert res.stderr == (
        f"error: {tmp_path / 'taken'} is a file, not a folder; use a folder for --out\n"
    )
    res = _run(tmp_path / "taken" / "run")
    assert res.exit_code == 1
    assert res.stderr == (
        f"error: {tmp_path / 'taken'} is a file, not a folder; use a folder for --out\n"
    )


def test_run_refuses_an_out_it_cannot_create(no_training) -> None:
    res = _run(Path("/sys/dadyn-no-such-folder/run"))
    assert res.exit_code == 1
    assert re.fullmatch(
        r"error: cannot create /sys/dadyn-no-such-folder/run \((Operation not permitted|"
        r"Permission denied)\); use a folder you can write to for --out\n",
        res.stderr,
    ), res.stderr


def test_run_refuses_a_read_only_out(
    tmp_path: Path, no_training, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The folder is read-only as the kernel says it for a user (root writes anyway), by
    a monkeypatched ``os.open`` refusing the lock file inside it."""
    out = tmp_path / "ro"
    out.mkdir()
    real_open = os.open

    def read_only(path: str | os.PathLike[str], flags: int, *args: object) -> int:
        if Path(path).parent == out and flags & os.O_CREAT:
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_open(path, flags, *args)

    monkeypatch.setattr(os, "open", read_only)
    res = _run(out)
    monkeypatch.undo()
    assert res.exit_code == 1
    assert res.stderr == (
        f"error: cannot write in {out} (Permission denied); make it writable or use another "
        "folder for --out\n"
    )


def test_a_second_run_on_one_out_is_refused_with_the_first_ones_pid(
    tmp_path: Path, no_training, other_process: int
) -> None:
    out = _locked(tmp_path / "run", other_process)
    res = _run(out)
    assert res.exit_code == 1
    assert res.stderr == _in_use(out, other_process)
    assert (out / LOCK_FILE).read_text() == f"{other_process}\n"


def test_a_lock_left_by_a_dead_process_is_taken_over(tmp_path: Path) -> None:
    out = _locked(tmp_path / "run", _dead_pid())
    with output_lock(out) as folder:
        assert (folder / LOCK_FILE).read_text() == f"{os.getpid()}\n"
        with (
            pytest.raises(ValueError, match=re.escape(f"(pid {os.getpid()})")),
            output_lock(out),
        ):
            pass
    assert not (out / LOCK_FILE).exists()
    assert out.is_dir()


def test_a_folder_made_for_a_failed_command_is_removed_again(tmp_path: Path) -> None:
    out = tmp_path / "new" / "run"
    with pytest.raises(RuntimeError), output_lock(out):
        assert out.is_dir()
        raise RuntimeError("failed")
    assert not out.exists()


def test_import_simulate_compare_and_report_refuse_a_locked_folder(
    tmp_path: Path, other_process: int
) -> None:
    out = _locked(tmp_path / "out", other_process)
    (tmp_path / "log.csv").write_text("t,x\n0,1\n")
    (tmp_path / "map.toml").write_text("")
    commands = {
        "import": ["import", "csv", str(tmp_path / "log.csv"), "--mapping",
                   str(tmp_path / "map.toml"), "--out", str(out)],
        "simulate": ["simulate", "microcat", "--minutes", "0.5", "--out", str(out)],
        "compare": ["compare", "--out", str(out), "--epochs", "1"],
    }  # fmt: skip
    for name, args in commands.items():
        res = runner.invoke(app, args)
        assert res.exit_code == 1, name
        assert res.stderr == _in_use(out, other_process), name
    for f in RunFolder.REQUIRED_FILES:
        (out / f).write_text("{}")
    res = runner.invoke(app, ["report", str(out)])
    assert res.exit_code == 1
    assert res.stderr == _in_use(out, other_process, "RUN_DIR")


def test_an_os_error_is_one_line_with_the_path_and_the_fix(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cache = tmp_path / "cache" / "ucat"

    def denied(*args: object, **kwargs: object) -> None:
        raise PermissionError(13, "Permission denied", str(cache))

    monkeypatch.setattr(dadyn.experiment, "load_dataset", denied)
    res = _run(tmp_path / "run")
    assert res.exit_code == 1
    assert res.stderr == (
        f"error: {cache}: Permission denied; check its permissions, or use another path\n"
    )
    assert not (tmp_path / "run").exists()


def _interrupted_in_training(*args: object, reporter: RichReporter, **kwargs: object) -> None:
    reporter.start("autoencoder", 2)
    reporter.advance("autoencoder")
    reporter.end("autoencoder")
    reporter.start("target-only", 50)
    reporter.advance("target-only")
    reporter.advance("target-only")
    raise KeyboardInterrupt


def test_ctrl_c_in_training_says_the_epoch_and_that_nothing_was_written(
    tmp_path: Path, toy_run: pytest.MonkeyPatch
) -> None:
    toy_run.setattr(dadyn.experiment, "run_experiment", _interrupted_in_training)
    res = _run(tmp_path / "run")
    assert res.exit_code == 130
    assert res.stderr == ("interrupted at epoch 3 of 50 (training target-only); nothing written\n")
    assert not (tmp_path / "run").exists()


def test_ctrl_c_before_training_says_so(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(dadyn.experiment, "load_dataset", interrupted)
    res = _run(tmp_path / "run")
    assert res.exit_code == 130
    assert res.stderr == "interrupted while loading the data; nothing written\n"


def test_a_window_config_that_leaves_too_few_windows_is_refused_or_warned(
    tmp_path: Path,
    toy_recordings,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from dadyn.data.dataset import build_dataset
    from dadyn.data.windows import WindowConfig
    from dadyn.experiment import ExperimentConfig

    def load(config: ExperimentConfig) -> TransferDataset:
        assert isinstance(config.window, WindowConfig)
        src, tgt = toy_recordings
        return build_dataset(src, tgt, window=config.window, source_name="ucat",
                             target_name="microcat")  # fmt: skip

    monkeypatch.setattr(dadyn.experiment, "load_dataset", load)
    monkeypatch.setattr(SupervisedRow, "fit", _never_trains)
    res = _run(tmp_path / "run", "-o", "window.stride=100000")
    assert res.exit_code == 1
    assert res.stderr == (
        "error: window.stride=100000 with window.length=50 leaves 2 training windows of ucat, "
        "fewer than 16; lower window.stride or window.length, or give more training data\n"
    )
    res = _run(tmp_path / "run", "-o", "window.stride=2", "-o", "train.batch_size=5000")
    assert res.stderr.splitlines()[0] == (
        "warning: window.stride=2 with window.length=50 leaves 1442 training windows of ucat, "
        "fewer than one batch (train.batch_size=5000): each epoch is one small step"
    )
    assert res.exit_code == INTERNAL_EXIT and "training started" in res.stderr
