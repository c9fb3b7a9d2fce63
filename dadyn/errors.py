"""dadyn's errors about bad input: located issues, one base error, one pydantic formatter.

An :class:`Issue` reads ``"<file>: <place>: <message>"``, e.g.
``"runs/a.csv: column 'time', row 17: time does not increase (12.34 after 12.36)"`` or
``"m.toml: columns.roll.unit: unknown unit 'deg/s'"``. A :class:`DadynError` carries every
issue found in one pass, so that a user fixes a file in one go. The module imports nothing of
dadyn, so that any layer can use it.
"""

from __future__ import annotations

import difflib
import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from types import UnionType
from typing import Any, Self, Union, get_args, get_origin

from pydantic import BaseModel, ValidationError

__all__ = [
    "DadynError",
    "ExportError",
    "Issue",
    "Notice",
    "format_loc",
    "validation_issues",
    "validation_message",
]


@dataclass(frozen=True)
class Issue:
    """One problem in an input: the file, the place in it, and what is wrong.

    Attributes
    ----------
    source
        The file (a recording, a sidecar, a log, a mapping, a ``robot.toml``) or other origin.
    where
        A free place in it (``"topic '/imu'"``, ``"columns.roll.unit"``), or ``None``.
    message
        What is wrong, in words.
    column
        The table column concerned, if any.
    row
        The 0-based data row concerned, if any.
    """

    source: str
    where: str | None
    message: str
    column: str | None = field(default=None, kw_only=True)
    row: int | None = field(default=None, kw_only=True)

    def __str__(self) -> str:
        place = []
        if self.column is not None:
            place.append(f"column {self.column!r}")
        if self.row is not None:
            place.append(f"row {self.row}")
        if self.where:
            place.append(self.where)
        if place:
            return f"{self.source}: {', '.join(place)}: {self.message}"
        return f"{self.source}: {self.message}"


class Notice(UserWarning):
    """Something a user should know that is no problem (a dataset simulated on first use):
    a warning category, so that it goes wherever the caller's warnings go; the command line
    prints it as one ``note: <message>`` line."""


class DadynError(ValueError):
    """Base of dadyn's bad-input errors; ``str()`` lists every issue, one a line.

    Parameters
    ----------
    issues
        The issues, in the order they were found (at least one; repeats are dropped), or a
        message for an error that no single file locates.

    Attributes
    ----------
    issues
        The issues (empty when the error was given a message).
    """

    def __init__(self, issues: Iterable[Issue] | Issue | str) -> None:
        if isinstance(issues, str):
            self.issues: tuple[Issue, ...] = ()
            super().__init__(issues)
            return
        items = (issues,) if isinstance(issues, Issue) else tuple(dict.fromkeys(issues))
        if not items:
            raise ValueError(f"{type(self).__name__} needs at least one issue")
        self.issues = items
        super().__init__("\n".join(str(i) for i in items))

    def __reduce__(self) -> tuple[type[Self], tuple[tuple[Issue, ...] | str]]:
        return type(self), (self.issues or str(self),)


class ExportError(DadynError):
    """A row, model part or plugin that cannot be exported (which part, and why)."""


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


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def format_loc(loc: Sequence[int | str], prefix: str = "") -> str:
    """A pydantic location as a TOML key path: ``fins[0].area``, ``aligner.params.sigma``;
    a key that is not a bare TOML key is quoted (``columns."gyro x"``, ``columns."a\\nb"``),
    so that the path stays on one line."""
    out = prefix
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            key = str(part)
            if not _BARE_KEY.fullmatch(key):
                key = json.dumps(key, ensure_ascii=not key.isprintable())
            out += f".{key}" if out else key
    return out or "(top level)"


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def validation_issues(
    exc: ValidationError,
    source: str,
    model: type[BaseModel] | None = None,
    *,
    prefix: str = "",
) -> list[Issue]:
    """One :class:`Issue` per pydantic error, located by TOML key path below ``prefix``.

    The offending value is quoted (``(got -1)``) unless the field is missing or a validator
    wrote the message; an unknown key gets a "did you mean" instead when ``model`` is given
    and a field name is close.
    """
    issues = []
    for err in exc.errors(include_url=False):
        loc = [p for p in err["loc"] if not (isinstance(p, str) and p.startswith("function-"))]
        message = err["msg"].removeprefix("Value error, ")
        close = []
        if err["type"] == "extra_forbidden" and model is not None and loc:
            names = _fields_at(model, loc[:-1])
            close = difflib.get_close_matches(str(loc[-1]), names, n=1, cutoff=0.6)
        if close:
            message += f" (did you mean {close[0]!r}?)"
        elif err["type"] not in ("missing", "value_error", "assertion_error"):
            message += f" (got {_short(err['input'])})"
        issues.append(Issue(source, format_loc(loc, prefix), message))
    return issues


def validation_message(
    exc: ValidationError, what: str, model: type[BaseModel] | None = None, *, prefix: str = ""
) -> str:
    """``what`` and its errors, for inputs that no file locates (a merged config, a plugin's
    parameters): one line ``<what>: <key path>: <message>`` for a single error, else ``what``
    followed by one indented ``<key path>: <message>`` line per error."""
    lines = [f"{i.where}: {i.message}" for i in validation_issues(exc, what, model, prefix=prefix)]
    if len(lines) == 1:
        return f"{what}: {lines[0]}"
    return f"{what}:\n  " + "\n  ".join(lines)
