"""``local``: the jobs in this process for one worker, else in a spawned process pool."""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from typing import Any

from dadyn.execution import Executor, Job, OnDone, one_thread


class LocalExecutor(Executor):
    """Runs the jobs on this machine: one at a time in this process when one runs at once
    (torch's thread count left as it is), else in a pool of spawned processes, one torch
    thread each. Nothing to start or install."""

    name = "local"

    def run(self, fn: Callable[..., Any], jobs: Sequence[Job], on_done: OnDone) -> None:
        slots = self.slots(len(jobs))
        if slots <= 1:
            for index, job in enumerate(jobs):
                try:
                    result = fn(*job)
                except Exception as exc:
                    on_done(index, exc)
                else:
                    on_done(index, result)
            return
        with ProcessPoolExecutor(
            max_workers=slots,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=one_thread,
        ) as pool:
            futures: dict[Future[Any], int] = {
                pool.submit(fn, *job): index for index, job in enumerate(jobs)
            }
            for future in as_completed(futures):
                exc = future.exception()
                on_done(futures[future], exc if exc is not None else future.result())
