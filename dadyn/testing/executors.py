"""The executor check, and the job it runs."""

from __future__ import annotations

from typing import Any

import torch

from dadyn.execution.executor import Executor
from dadyn.plugin import PluginConfig
from dadyn.testing.contract import (
    _build,
    _fail,
    check_config,
    check_contract,
)

EXECUTOR_FAILING_JOB = 2
"""The job of :func:`check_executor` that raises."""


def executor_job(x: int, delay: float) -> tuple[int, int, int]:
    """A job of :func:`check_executor`: ``x²``, the process id and the most threads any of
    torch, BLAS or OpenMP would use, after ``delay`` seconds; job :data:`EXECUTOR_FAILING_JOB`
    raises a ``ValueError`` instead."""
    import os
    import time

    from threadpoolctl import threadpool_info

    time.sleep(delay)
    if x == EXECUTOR_FAILING_JOB:
        raise ValueError(f"job {x} fails on purpose")
    pools = [int(pool["num_threads"]) for pool in threadpool_info()]
    return x * x, os.getpid(), max([torch.get_num_threads(), *pools])


def _check_outcomes(cls: type, outcomes: list[tuple[int, Any]], n: int) -> None:
    import os

    indices = sorted(i for i, _ in outcomes)
    if indices != list(range(n)):
        raise _fail(cls, f"on_done was called for jobs {indices}, not once for each of 0 … {n - 1}")
    for index, outcome in outcomes:
        if index == EXECUTOR_FAILING_JOB:
            if not (isinstance(outcome, ValueError) and "fails on purpose" in str(outcome)):
                raise _fail(
                    cls, f"the failing job reached on_done as {outcome!r}, not its ValueError"
                )
            continue
        if isinstance(outcome, BaseException):
            raise _fail(cls, f"job {index} failed: {type(outcome).__name__}: {outcome}")
        value, pid, threads = outcome
        if value != index * index:
            raise _fail(cls, f"job {index} gave {value} to on_done, the result of another job")
        if pid != os.getpid() and threads != 1:
            raise _fail(
                cls,
                f"a worker process ran job {index} on {threads} torch, BLAS or OpenMP "
                "threads, not 1",
            )


def check_executor(
    cls: type, config: PluginConfig | None = None, *, workers: int = 2, n_jobs: int = 6
) -> None:
    """Check an executor class against the executor contract; raise AssertionError if broken.

    Built by ``from_config(config, workers=workers)`` and used as a context manager, ``run``
    of :func:`executor_job` over ``n_jobs`` jobs (job 0 the slowest, so that a parallel
    executor ends it after others) must call ``on_done`` in this thread once per job with its
    own index and result, whatever order they end in; the failing job's ``ValueError`` must
    reach ``on_done`` while every other job still finishes; a job run in another process
    must have one torch, BLAS and OpenMP thread; an empty job list must call nothing; and the
    executor must run jobs again after a second ``start``.
    """
    import threading

    check_contract(cls, Executor)
    cfg = check_config(cls, config)
    executor = _build(cls, cfg, 0, {"workers": workers})
    if not isinstance(executor, Executor):
        raise _fail(cls, f"from_config built a {type(executor).__name__}, not an Executor")
    slots = executor.slots(n_jobs)
    if not (isinstance(slots, int) and 1 <= slots <= n_jobs):
        raise _fail(cls, f"slots({n_jobs}) is {slots!r}, not a count from 1 to {n_jobs}")
    jobs = [(x, 0.3 if x == 0 else 0.0) for x in range(n_jobs)]
    for _ in range(2):
        with executor:
            empty, _ = _run_jobs(executor, [])
            if empty:
                raise _fail(cls, "called on_done for an empty job list")
            outcomes, threads = _run_jobs(executor, jobs)
        _check_outcomes(cls, outcomes, n_jobs)
        if threads != {threading.get_ident()}:
            raise _fail(cls, "called on_done from another thread than run's")


def _run_jobs(executor: Executor, jobs: list[tuple[Any, ...]]) -> tuple[list[Any], set[int]]:
    """The (index, outcome) pairs ``run`` gave ``on_done``, and the threads it called from."""
    import threading

    outcomes: list[tuple[int, Any]] = []
    threads: set[int] = set()

    def on_done(index: int, outcome: Any) -> None:
        threads.add(threading.get_ident())
        outcomes.append((index, outcome))

    try:
        executor.run(executor_job, jobs, on_done)
    except Exception as exc:
        raise _fail(
            type(executor),
            f"run raised {type(exc).__name__}: {exc}; a job's exception must reach on_done",
        ) from exc
    return outcomes, threads
