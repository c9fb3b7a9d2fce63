"""Progress events on the terminal (one rich bar per stage with its losses and ETA) or, without
a terminal (a log, CI, a pipe), as plain lines: one when a stage starts and ends, and the
open stages' state at least every :data:`PLAIN_INTERVAL_S` seconds in between."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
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

PLAIN_INTERVAL_S = 30.0
"""Without a terminal, the longest wait between two progress lines [s]."""


def _duration(seconds: float) -> str:
    minutes, secs = divmod(round(seconds), 60)
    return f"{minutes}m{secs:02d}s" if minutes else f"{secs}s"


@dataclass
class _Stage:
    total: int
    started: float
    done: int = 0
    metrics: str = ""
    ended: bool = False


@dataclass
class PlainProgress:
    """Progress as plain lines on ``console`` (no colours, no cursor moves), the open stages'
    state printed by a background thread whenever ``interval`` seconds pass without a line."""

    console: Console
    interval: float = PLAIN_INTERVAL_S
    clock: Callable[[], float] = time.monotonic
    stages: dict[str, _Stage] = field(default_factory=dict)
    _last: float = 0.0
    _stop: threading.Event = field(default_factory=threading.Event)
    _thread: threading.Thread | None = None
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def _print(self, text: str) -> None:
        with self._lock:
            self.console.print(text, soft_wrap=True, markup=False, highlight=False)
            self._last = self.clock()

    def status(self, stage: str) -> str:
        """``training autoencoder: 12/50, 0m41s elapsed, about 2m10s left  recon 0.12``."""
        s = self.stages[stage]
        elapsed = self.clock() - s.started
        left = (
            f", about {_duration(elapsed / s.done * (s.total - s.done))} left"
            if 0 < s.done < s.total
            else ""
        )
        tail = f"  {s.metrics}" if s.metrics else ""
        return f"{stage}: {s.done}/{s.total}, {_duration(elapsed)} elapsed{left}{tail}"

    def start(self, stage: str, total: int) -> None:
        self.stages[stage] = _Stage(total=total, started=self.clock())
        self._print(f"{stage}: started ({total})")

    def advance(self, stage: str, metrics: str) -> None:
        s = self.stages[stage]
        s.done, s.metrics = s.done + 1, metrics

    def end(self, stage: str) -> None:
        s = self.stages[stage]
        s.done, s.ended = s.total, True
        self._print(f"{stage}: done ({_duration(self.clock() - s.started)})")

    def tick(self) -> None:
        """Print each open stage's state if ``interval`` passed since the last line."""
        if self.clock() - self._last < self.interval:
            return
        for stage, s in list(self.stages.items()):
            if not s.ended:
                self._print(self.status(stage))

    def _run(self) -> None:
        while not self._stop.wait(min(self.interval, 1.0)):
            self.tick()

    def begin(self) -> None:
        self._last = self.clock()
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="dadyn-progress", daemon=True)
        self._thread.start()

    def finish(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()


class RichReporter:
    """A :class:`dadyn.progress.Reporter` drawing rich progress bars on a terminal, and plain
    lines (:class:`PlainProgress`) without one; nothing when ``quiet``."""

    def __init__(
        self, console: Console, *, quiet: bool = False, interval: float = PLAIN_INTERVAL_S
    ) -> None:
        self.enabled = not quiet and console.is_terminal
        self.plain = None if quiet or console.is_terminal else PlainProgress(console, interval)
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
        if self.plain is not None:
            self.plain.begin()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self.plain is not None:
            self.plain.finish()
        self.progress.stop()

    def start(self, stage: str, total: int) -> None:
        self._tasks[stage] = self.progress.add_task(stage, total=total, metrics="")
        if self.plain is not None:
            self.plain.start(stage, total)

    def advance(self, stage: str, metrics: dict[str, float] | None = None) -> None:
        shown = "  ".join(
            f"{k} {v:.3g}" for k, v in (metrics or {}).items() if not k.startswith("aligner_")
        )
        self.progress.update(self._tasks[stage], advance=1, metrics=shown)
        if self.plain is not None:
            self.plain.advance(stage, shown)

    def end(self, stage: str) -> None:
        task = self._tasks[stage]
        self.progress.update(task, completed=self.progress.tasks[task].total)
        self._ended.append(stage)
        if self.plain is not None:
            self.plain.end(stage)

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
