"""Importer errors: every problem names the file and the place in it.

An :class:`Issue` reads ``"<file>: <where>: <message>"``, e.g.
``"logs/run1.csv: column 'gx', rows 200–349: 150 missing values in a row ..."``. Errors carry
every issue found in one pass, so that a user fixes a mapping or a log in one go.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from types import UnionType
from typing import Any, Self, Union, get_args, get_origin

from pydantic import BaseModel, ValidationError

__all__ = [
    "ImporterError",
    "Issue",
    "MappingError",
    "SourceError",
    "validation_issues",
]


@dataclass(frozen=True)
class Issue:
    """One problem: where it is and what is wrong.

    Attributes
    ----------
    source
        The file (a log, a bag, a mapping or a ``robot.toml``).
    where
        The place in it (``"column 'gx', row 17 (line 19)"``, ``"topic '/imu'"``,
        ``"columns.roll.unit"``), or ``None`` for the whole file.
    message
        What is wrong, in words.
    """

    source: str
    where: str | None
    message: str

    def __str__(self) -> str:
        if self.where:
            return f"{self.source}: {self.where}: {self.message}"
        return f"{self.source}: {self.message}"


class ImporterError(ValueError):
    """Base of the importer's errors; ``str()`` lists every issue, one a line.

    Attributes
    ----------
    issues
        The issues, in the order they were found (at least one).
    """

    def __init__(self, issues: Iterable[Issue] | Issue) -> None:
        items = (issues,) if isinstance(issues, Issue) else tuple(dict.fromkeys(issues))
        if not items:
            raise ValueError(f"{type(self).__name__} needs at least one issue")
        self.issues: tuple[Issue, ...] = items
        super().__init__("\n".join(str(i) for i in items))

    def __reduce__(self) -> tuple[type[Self], tuple[tuple[Issue, ...]]]:
        return type(self), (self.issues,)


class MappingError(ImporterError):
    """The mapping (or a ``robot.toml``) is not valid TOML or does not validate."""


class SourceError(ImporterError):
    """The input log cannot be read, or its data cannot become a canonical recording."""


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models an annotation can hold, looking through unions and containers."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    origin = get_origin(annotation)
    if origin in (Union, UnionType) or origin is not None:
        return [m for arg in get_args(annotation) for m in _models_in(arg)]
    return []


def _fields_at(model: type[BaseModel], loc: Sequence[int | str]) -> list[str]:
    """The field names (aliases where set) of the model found at ``loc`` below ``model``.

    A part that names no field is taken for a table key or list index, which stays at the
    model the container holds.
    """
    models = [model]
    for part in loc:
        fields = [
            f
            for m in models
            for n, f in m.model_fields.items()
            if not isinstance(part, int) and part in (n, f.alias)
        ]
        if fields:
            models = [m for f in fields for m in _models_in(f.annotation)]
    return sorted({f.alias or n for m in models for n, f in m.model_fields.items()})


def format_loc(loc: Sequence[int | str]) -> str:
    """A pydantic location as a TOML key path: ``fins[0].area``, ``columns.roll.unit``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out or "(top level)"


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def validation_issues(
    exc: ValidationError, source: str, model: type[BaseModel] | None = None
) -> list[Issue]:
    """One :class:`Issue` per pydantic error, located by TOML key path.

    Unknown keys get a "did you mean" when ``model`` is given and a field name is close.
    """
    issues = []
    for err in exc.errors(include_url=False):
        loc = [p for p in err["loc"] if not (isinstance(p, str) and p.startswith("function-"))]
        message = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden" and model is not None and loc:
            names = _fields_at(model, loc[:-1])
            close = difflib.get_close_matches(str(loc[-1]), names, n=1, cutoff=0.6)
            if close:
                message += f" (did you mean {close[0]!r}?)"
        elif err["type"] not in ("missing", "value_error", "assertion_error"):
            message += f" (got {_short(err['input'])})"
        issues.append(Issue(source, format_loc(loc), message))
    return issues
