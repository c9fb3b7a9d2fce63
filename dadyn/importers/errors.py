"""Importer errors: every problem names the file and the place in it.

An :class:`~dadyn.errors.Issue` reads ``"<file>: <where>: <message>"``, e.g.
``"logs/run1.csv: column 'gx', rows 200–349: 150 missing values in a row ..."``. Errors carry
every issue found in one pass, so that a user fixes a mapping or a log in one go.
"""

from __future__ import annotations

from dadyn.errors import DadynError, Issue, validation_issues

__all__ = [
    "ImporterError",
    "Issue",
    "MappingError",
    "SourceError",
    "validation_issues",
]


class ImporterError(DadynError):
    """Base of the importer's errors; ``str()`` lists every issue, one a line.

    Attributes
    ----------
    issues
        The issues, in the order they were found (at least one).
    """


class MappingError(ImporterError):
    """The mapping (or a ``robot.toml``) is not valid TOML or does not validate."""


class SourceError(ImporterError):
    """The input log cannot be read, or its data cannot become a canonical recording."""
