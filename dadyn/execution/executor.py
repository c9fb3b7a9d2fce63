"""The executor seam: what runs a grid's cells, in this process, a process pool or a cluster.

``dadyn compare`` and ``dadyn curve`` hand their unfinished cells to one :class:`Executor`,
an ``executors`` plugin (built-ins: ``local``, ``ray``), through :meth:`Executor.run`: a
picklable module-level function, one argument tuple a job, and a callback told of each job's
result or exception as it ends. The executor decides where the jobs run; the caller decides
nothing about it beyond ``workers``.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Self

from dadyn.errors import DadynError
from dadyn.plugin import Plugin, PluginConfig

DEFAULT_EXECUTOR = "local"
"""The executor of ``--executor`` when none is named: nothing to start."""

Job = tuple[Any, ...]
"""One job: the positional arguments of the function the executor runs."""

OnDone = Callable[[int, Any], None]
"""``on_done(index, outcome)``: job ``index`` of the list ended with ``outcome``, its result
or the exception it raised (an :class:`Exception` instance)."""


class ExecutorError(DadynError):
    """An executor that cannot be used as asked: a missing package, an unreachable cluster,
    an option of another executor."""


ONE_THREAD_ENV: tuple[str, ...] = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
"""What a BLAS or OpenMP library loaded later reads for its thread count."""


def one_thread() -> None:
    """Give torch, and the BLAS and OpenMP pools numpy and scikit-learn use, one thread in a
    worker process: cells run side by side, one a core, without oversubscribing the cores
    (each pool defaults to one thread per core), and the numbers match a run on one thread
    whatever the core count. The pools already loaded are limited now; one loaded later
    (the cell's first ``import scipy``) reads :data:`ONE_THREAD_ENV`."""
    import torch
    from threadpoolctl import threadpool_limits

    os.environ.update(dict.fromkeys(ONE_THREAD_ENV, "1"))
    torch.set_num_threads(1)
    threadpool_limits(limits=1)


class Executor(Plugin, ABC):
    """Runs jobs, a function of each job's arguments, and reports each as it ends.

    Parameters
    ----------
    config
        The plugin's validated ``Config``.
    workers
        Jobs run at once; None leaves it to the executor (one per CPU core, or a cluster's
        CPUs). An executor running jobs in other processes gives each process one torch
        thread (:func:`one_thread`).

    Use it as a context manager: :meth:`start` acquires what :meth:`run` needs (and refuses,
    with an :class:`ExecutorError`, before any job runs), :meth:`close` releases what
    :meth:`start` acquired.
    """

    name: ClassVar[str]
    Config: ClassVar[type[PluginConfig]] = PluginConfig

    def __init__(self, config: PluginConfig, *, workers: int | None = None) -> None:
        if workers is not None and (isinstance(workers, bool) or workers < 1):
            raise ExecutorError(f"workers must be at least 1, got {workers}")
        self.config = config
        self.workers = workers

    def start(self) -> None:
        """Acquire what :meth:`run` needs (a cluster connection); nothing by default."""

    def close(self) -> None:
        """Release what :meth:`start` acquired; nothing by default."""

    def __enter__(self) -> Self:
        self.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def slots(self, n_jobs: int) -> int:
        """How many of ``n_jobs`` jobs run at once (at least 1): ``workers``, else one per
        CPU core, and never more than the jobs."""
        return max(1, min(n_jobs, self.workers or os.cpu_count() or 1))

    @abstractmethod
    def run(self, fn: Callable[..., Any], jobs: Sequence[Job], on_done: OnDone) -> None:
        """Run ``fn(*job)`` for every job and call ``on_done(index, outcome)`` in this
        process as each ends, in the order they end.

        ``fn`` is a module-level function and the jobs are picklable, so that they can run
        in another process or on another machine. An exception a job raises is its outcome:
        it reaches ``on_done`` and the other jobs still run. Returns once every job ended.
        """


def create_executor(
    name: str = DEFAULT_EXECUTOR,
    params: Mapping[str, Any] | None = None,
    *,
    workers: int | None = None,
) -> Executor:
    """The executor plugin ``name`` with ``params`` (validated against its ``Config``; an
    unknown name lists the installed ones) and ``workers``."""
    from dadyn.registry import registry

    executor = registry("executors").create(name, params, workers=workers)
    assert isinstance(executor, Executor)
    return executor


@dataclass
class Tally:
    """Cells done, running and failed, for progress: ``running`` is how many of those left
    the executor runs at once."""

    total: int
    slots: int
    done: int = 0
    failed: int = 0

    def end(self, ok: bool) -> dict[str, float]:
        """Count one cell that ended (``ok``: without an error); the figures to report."""
        if ok:
            self.done += 1
        else:
            self.failed += 1
        left = self.total - self.done - self.failed
        return {"done": self.done, "running": min(self.slots, left), "failed": self.failed}
