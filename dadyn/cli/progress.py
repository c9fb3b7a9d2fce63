"""Rich rendering of progress events: one bar per stage with its losses and ETA."""

from __future__ import annotations

from types import TracebackType

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


class RichReporter:
    """A :class:`dadyn.progress.Reporter` drawing rich progress bars.

    Quiet (draws nothing) when ``quiet`` is set or the console is not a terminal.
    """

    def __init__(self, console: Console, *, quiet: bool = False) -> None:
        self.enabled = not quiet and console.is_terminal
        self.progress = Progress(
            TextColumn("[bold]{task.description:<18}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TextColumn("eta"),
            TimeRemainingColumn(),
            TextColumn("{task.fields[metrics]}"),
            console=console,
            disable=not self.enabled,
        )
        self._tasks: dict[str, TaskID] = {}
        self._ended: list[str] = []

    def __enter__(self) -> RichReporter:
        self.progress.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.progress.stop()

    def start(self, stage: str, total: int) -> None:
        self._tasks[stage] = self.progress.add_task(stage, total=total, metrics="")

    def advance(self, stage: str, metrics: dict[str, float] | None = None) -> None:
        shown = "  ".join(
            f"{k} {v:.3g}" for k, v in (metrics or {}).items() if not k.startswith("aligner_")
        )
        self.progress.update(self._tasks[stage], advance=1, metrics=shown)

    def end(self, stage: str) -> None:
        task = self._tasks[stage]
        self.progress.update(task, completed=self.progress.tasks[task].total)
        self._ended.append(stage)

    def where(self) -> str | None:
        """Where the work stands, for a message at Ctrl-C: ``"at epoch 3 of 50 (training
        autoencoder)"``, ``"after training target-only"``, or ``None`` before any stage."""
        open_stages = [s for s in self._tasks if s not in self._ended]
        if open_stages:
            stage = open_stages[-1]
            task = self.progress.tasks[self._tasks[stage]]
            done = int(task.completed)
            total = int(task.total or 0)
            return f"at epoch {min(done + 1, total)} of {total} (training {stage})"
        if self._ended:
            return f"after training {self._ended[-1]}"
        return None
