"""The rich console every ``dadyn`` command prints to (stdout), and the command's clock.

On a terminal it is as wide as the terminal, and ``COLUMNS`` sets its width. In a log or a
pipe (no terminal, no ``COLUMNS``) it is :data:`PIPE_WIDTH` wide, so that tables keep their
natural width instead of rich's 80-column default, which cuts column headers and cells.
"""

from __future__ import annotations

import os
import sys
import time

from rich.console import Console

PIPE_WIDTH = 400
"""The console's width without a terminal: wider than any table dadyn prints."""


def _width() -> int | None:
    if "COLUMNS" in os.environ or sys.stdout.isatty():
        return None
    return PIPE_WIDTH


console = Console(width=_width())

_started = time.monotonic()


def start_command() -> None:
    """Set up for a command (the command line calls it before each): its clock starts and
    the console's width follows the terminal, ``COLUMNS`` or the pipe of this call."""
    global _started
    _started = time.monotonic()
    columns = os.environ.get("COLUMNS", "")
    console.width = int(columns) if columns.isdigit() else _width()  # type: ignore[assignment]


def command_seconds() -> float:
    """Seconds since the command started (or the command line was loaded): what a closing
    ``(N s)`` reports."""
    return time.monotonic() - _started
