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
