"""The rich console every ``dadyn`` command prints to (stdout)."""

from __future__ import annotations

from rich.console import Console

console = Console()
