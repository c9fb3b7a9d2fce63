"""Progress events: library code reports through a :class:`Reporter` and never prints."""

from __future__ import annotations

from typing import Protocol


class Reporter(Protocol):
    """Receives progress events; the CLI renders them with rich, tests collect them."""

    def start(self, stage: str, total: int) -> None:
        """A stage of ``total`` units (epochs, recordings, ...) begins."""

    def advance(self, stage: str, metrics: dict[str, float] | None = None) -> None:
        """One unit of ``stage`` is done; ``metrics`` holds its latest figures."""

    def end(self, stage: str) -> None:
        """The stage is finished."""


class NullReporter:
    """Drops every event."""

    def start(self, stage: str, total: int) -> None:
        pass

    def advance(self, stage: str, metrics: dict[str, float] | None = None) -> None:
        pass

    def end(self, stage: str) -> None:
        pass
