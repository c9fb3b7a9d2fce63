"""Running a grid's cells: the :class:`~dadyn.execution.executor.Executor` seam that
``dadyn compare`` and ``dadyn curve`` share (``executors`` plugins: ``local``, ``ray``)."""

from dadyn.execution.executor import (
    DEFAULT_EXECUTOR,
    Executor,
    ExecutorError,
    Job,
    OnDone,
    Tally,
    create_executor,
    one_thread,
)

__all__ = [
    "DEFAULT_EXECUTOR",
    "Executor",
    "ExecutorError",
    "Job",
    "OnDone",
    "Tally",
    "create_executor",
    "one_thread",
]
