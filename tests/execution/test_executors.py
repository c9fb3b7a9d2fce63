"""The executor seam: the built-in local executor's conformance, the check's own failures, and
the refusals of an executor that cannot be used, each before any cell runs."""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest

from dadyn.cli import app
from dadyn.execution import Executor, ExecutorError, Job, OnDone, Tally, create_executor
from dadyn.registry import UnknownPluginError
from dadyn.testing import check_executor
from dadyn.testing.executors import EXECUTOR_FAILING_JOB, executor_job
from dadyn_executors.local import LocalExecutor
from dadyn_executors.ray import RayConfig, RayExecutor
from tests.compare.toy import compare_args, runner
from tests.method.toy import toy_cli_args


def test_local_executor_conforms_in_this_process() -> None:
    check_executor(LocalExecutor, workers=1)


@pytest.mark.slow
def test_local_executor_conforms_in_a_process_pool() -> None:
    check_executor(LocalExecutor, workers=2)


def test_the_process_pool_gives_each_jobs_outcome_from_a_one_thread_worker() -> None:
    """One round of three jobs on two spawned workers (the check above runs two rounds with a
    slow job): each result or exception reaches ``on_done`` here under its own index."""
    outcomes: dict[int, Any] = {}
    jobs = [(3, 0.0), (EXECUTOR_FAILING_JOB, 0.0), (4, 0.0)]
    with LocalExecutor(LocalExecutor.Config(), workers=2) as executor:
        executor.run(executor_job, jobs, outcomes.__setitem__)
    assert sorted(outcomes) == [0, 1, 2]
    assert isinstance(outcomes[1], ValueError)
    assert str(outcomes[1]) == f"job {EXECUTOR_FAILING_JOB} fails on purpose"
    (nine, first, threads), (sixteen, last, more) = outcomes[0], outcomes[2]
    assert (nine, sixteen) == (9, 16)
    assert os.getpid() not in {first, last} and threads == more == 1


class _SwallowsErrors(LocalExecutor):
    """Drops the failing job instead of reporting it."""

    name = "swallows"

    def run(self, fn: Callable[..., Any], jobs: Sequence[Job], on_done: OnDone) -> None:
        def keep(index: int, outcome: Any) -> None:
            if not isinstance(outcome, BaseException):
                on_done(index, outcome)

        super().run(fn, jobs, keep)


class _StopsAtAnError(Executor):
    """Lets a job's exception escape run, so the later jobs never run."""

    name = "stops"

    def run(self, fn: Callable[..., Any], jobs: Sequence[Job], on_done: OnDone) -> None:
        for index, job in enumerate(jobs):
            on_done(index, fn(*job))


class _MixesUpJobs(LocalExecutor):
    """Reports each outcome under the next job's index."""

    name = "mixes"

    def run(self, fn: Callable[..., Any], jobs: Sequence[Job], on_done: OnDone) -> None:
        super().run(fn, jobs, lambda i, outcome: on_done((i + 1) % len(jobs), outcome))


def _torch_thread_only() -> None:
    """A worker initialiser that leaves numpy's BLAS on four threads."""
    import torch
    from threadpoolctl import threadpool_limits

    torch.set_num_threads(1)
    threadpool_limits(limits=4)


class _ManyBlasThreads(Executor):
    """A pool whose workers keep torch on one thread but give BLAS four."""

    name = "blas"

    def run(self, fn: Callable[..., Any], jobs: Sequence[Job], on_done: OnDone) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(2, mp_context=context, initializer=_torch_thread_only) as pool:
            futures = [pool.submit(fn, *job) for job in jobs]
            for index, future in enumerate(futures):
                exc = future.exception()
                on_done(index, exc if exc is not None else future.result())


@pytest.mark.slow
def test_check_executor_catches_blas_threads_in_a_worker() -> None:
    with pytest.raises(AssertionError, match="on 4 torch, BLAS or OpenMP threads, not 1"):
        check_executor(_ManyBlasThreads, workers=2)


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (_SwallowsErrors, "on_done was called for jobs [0, 1, 3, 4, 5], not once for each"),
        (_StopsAtAnError, "run raised ValueError: job 2 fails on purpose; a job's exception must"),
        (_MixesUpJobs, "job 1 gave 0 to on_done, the result of another job"),
    ],
)
def test_check_executor_catches_a_broken_executor(cls: type, message: str) -> None:
    with pytest.raises(AssertionError) as err:
        check_executor(cls, workers=1)
    assert message in str(err.value)


def test_the_tally_counts_cells_done_running_and_failed() -> None:
    tally = Tally(total=5, slots=2)
    assert tally.end(True) == {"done": 1, "running": 2, "failed": 0}
    assert tally.end(False) == {"done": 1, "running": 2, "failed": 1}
    assert tally.end(True) == {"done": 2, "running": 2, "failed": 1}
    assert tally.end(True) == {"done": 3, "running": 1, "failed": 1}
    assert tally.end(True) == {"done": 4, "running": 0, "failed": 1}


def test_slots_are_the_workers_capped_by_the_jobs() -> None:
    assert LocalExecutor(LocalExecutor.Config(), workers=3).slots(2) == 2
    assert LocalExecutor(LocalExecutor.Config(), workers=3).slots(10) == 3
    assert LocalExecutor(LocalExecutor.Config(), workers=1).slots(0) == 1
    with pytest.raises(ExecutorError, match="workers must be at least 1, got 0"):
        LocalExecutor(LocalExecutor.Config(), workers=0)


def test_an_unknown_executor_lists_the_installed_ones() -> None:
    with pytest.raises(UnknownPluginError) as err:
        create_executor("rya")
    assert str(err.value) == (
        "unknown executors plugin 'rya'; installed: local, ray. Did you mean 'ray'?"
    )


def _without_ray(monkeypatch: pytest.MonkeyPatch) -> None:
    find_spec = importlib.util.find_spec

    def hide(name: str, *args: Any, **kwargs: Any) -> Any:
        return None if name == "ray" else find_spec(name, *args, **kwargs)

    monkeypatch.setattr(importlib.util, "find_spec", hide)


def test_ray_without_ray_installed_says_how_to_install_it(monkeypatch) -> None:
    _without_ray(monkeypatch)
    with pytest.raises(ExecutorError) as err:
        create_executor("ray", workers=2)
    assert str(err.value) == (
        "--executor ray needs Ray, which is not installed: pip install 'dadyn[ray]'"
    )


@pytest.mark.parametrize(
    ("address", "message"),
    [
        ("127.0.0.1:1", "cannot reach a Ray cluster at 127.0.0.1:1 ("),
        ("ray://127.0.0.1:1", "cannot reach a Ray cluster at ray://127.0.0.1:1 ("),
        ("headnode", "--ray-address 'headnode' is not HOST:PORT; give the head node's address"),
        ("10.0.0.1:port", "--ray-address '10.0.0.1:port' is not HOST:PORT"),
    ],
)
def test_an_unreachable_or_malformed_address_is_refused_before_ray_connects(
    address: str, message: str
) -> None:
    """Refused by the executor's own check, within its ``connect_timeout_s`` (how long it
    takes: ``benchmarks/test_executor_refusals.py``), before Ray's retries start."""
    executor = RayExecutor(RayConfig(address=address, connect_timeout_s=2), workers=2)
    with pytest.raises(ExecutorError) as err:
        executor.start()
    assert str(err.value).startswith(message)
    if "reach" in message:
        assert "within 2 s); start one with `ray start --head`" in str(err.value)
    import ray

    assert not ray.is_initialized()


def _one_line_error(res: Any) -> str:
    assert res.exit_code == 1, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    return lines[0]


def _compare(data_dirs: tuple[Path, Path], out: Path, *extra: str) -> Any:
    return runner.invoke(app, compare_args(data_dirs, out, *extra), env={"COLUMNS": "200"})


def _curve(data_dirs: tuple[Path, Path], out: Path, *extra: str) -> Any:
    args = ["curve", *toy_cli_args(data_dirs, out), "--minutes", "0", "--seeds", "1", *extra]
    return runner.invoke(app, args, env={"COLUMNS": "200"})


@pytest.mark.parametrize("command", [_compare, _curve])
def test_bad_executor_options_are_one_line_before_any_cell_runs(
    command: Callable[..., Any], data_dirs, tmp_path: Path, monkeypatch
) -> None:
    out = tmp_path / "out"
    line = _one_line_error(command(data_dirs, out, "--executor", "rya"))
    assert (
        line == "error: unknown executors plugin 'rya'; installed: local, ray. Did you mean 'ray'?"
    )
    line = _one_line_error(command(data_dirs, out, "--ray-address", "127.0.0.1:1"))
    assert line == (
        "error: --ray-address is an option of --executor ray, not --executor local; "
        "add --executor ray or leave out --ray-address"
    )
    line = _one_line_error(
        command(data_dirs, out, "--executor", "ray", "--ray-address", "127.0.0.1:1")
    )
    assert line.startswith("error: cannot reach a Ray cluster at 127.0.0.1:1 (")
    assert "within 5 s); start one with `ray start --head`" in line
    _without_ray(monkeypatch)
    line = _one_line_error(command(data_dirs, out, "--executor", "ray"))
    assert line.endswith("needs Ray, which is not installed: pip install 'dadyn[ray]'")
    assert not (out / "cells").exists()


@pytest.mark.slow
def test_a_curve_cell_that_raises_is_named_after_the_others_ran(data_dirs, tmp_path: Path) -> None:
    out = tmp_path / "curve"
    (out / "cells").mkdir(parents=True)
    (out / "cells" / "min0-seed0").write_text("a file where the cell folder goes")
    line = _one_line_error(_curve(data_dirs, out, "--minutes", "0,0.3"))
    assert line.startswith(
        "error: 1 of 2 curve cells failed (the others are kept; rerun to retry): "
        "min0-seed0: NotADirectoryError: "
    ), line
    assert (out / "cells" / "min0.3-seed0" / "results.csv").is_file()
