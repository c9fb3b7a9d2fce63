"""The export's errors: parts that cannot be exported, files that are not exports, bad logs."""

from __future__ import annotations

from dadyn.errors import DadynError, ExportError

__all__ = ["ExportError", "InputMismatchError", "NotAnExportError"]


class NotAnExportError(DadynError):
    """A file that is not a dadyn export, or whose metadata disagrees with its graph."""


class InputMismatchError(DadynError):
    """Input whose columns or sample rate do not match the exported model's metadata."""
