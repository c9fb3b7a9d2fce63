"""Names that become path components: robots, recordings, rows, cells, plugins, run folders.

A name is data, never a path: :func:`safe_name` refuses one that could leave its folder or hide
in a listing (a separator, ``..``, a leading dot, a control or bidirectional-override character,
an empty or over-long name), so that ``runs/<name>`` always lies inside ``runs/``. Refusing
rather than rewriting keeps one name one folder: two names never map to the same path.
:func:`file_stem` turns free text that only labels a file (a figure's recording) into a stem.
"""

from __future__ import annotations

import re
import unicodedata

from dadyn.errors import DadynError, Issue

__all__ = [
    "MAX_NAME_LENGTH",
    "UnsafeNameError",
    "file_stem",
    "name_issue",
    "name_problem",
    "safe_name",
]

MAX_NAME_LENGTH = 255
"""The longest name accepted, in UTF-8 bytes: what a file name holds on common file systems."""

_FIX = "use letters, digits and '-', '_', '.', '@', '+', '=' (not starting with '.')"


class UnsafeNameError(DadynError):
    """A name (robot, recording, row, cell, plugin) that cannot be a path component."""


def name_problem(value: str) -> str | None:
    """Why ``value`` cannot be a file or folder name, or ``None`` when it can."""
    if not isinstance(value, str) or not value.strip():
        return "is empty"
    if "/" in value or "\\" in value:
        return "contains a path separator"
    if ".." in value:
        return "contains '..'"
    if value.startswith("."):
        return "starts with '.'"
    if value != value.strip():
        return "starts or ends with white space"
    odd = next((c for c in value if unicodedata.category(c)[0] in "CZ" and c != " "), None)
    if odd is not None:
        return f"contains the control or formatting character U+{ord(odd):04X}"
    if len(value.encode()) > MAX_NAME_LENGTH:
        return f"is {len(value.encode())} bytes long (a file name holds at most {MAX_NAME_LENGTH})"
    return None


def name_issue(kind: str, value: str, source: str, where: str | None = None) -> Issue | None:
    """The :class:`~dadyn.errors.Issue` of a name that cannot be a path component (see
    :func:`safe_name`), or ``None``; for readers that collect every problem of a file."""
    problem = name_problem(value)
    if problem is None:
        return None
    return Issue(
        source, where, f"{kind} {value!r} {problem}; it becomes a file or folder name, so {_FIX}"
    )


def safe_name(kind: str, value: str, source: str, where: str | None = None) -> str:
    """``value`` unchanged when it can be a file or folder name; refused otherwise.

    Parameters
    ----------
    kind
        What the name names (``"robot name"``, ``"recording id"``), for the message.
    value
        The name.
    source
        Where it comes from (a ``robot.toml``, a sidecar, a flag), the message's first part.
    where
        The field in ``source`` (``"name"``, ``"recording_id"``), if any.

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    UnsafeNameError
        One line, e.g. ``"labs/x/robot.toml: name: robot name '../x' contains a path
        separator; it becomes a file or folder name, so use letters, digits and ..."``.
    """
    issue = name_issue(kind, value, source, where)
    if issue is not None:
        raise UnsafeNameError(issue)
    return value


_STEM_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def file_stem(text: str, default: str = "file") -> str:
    """A file-name stem for free text that only labels a file: runs of characters other than
    letters, digits and ``._-`` become ``_``, leading and trailing dots and ``_`` go, and what
    is left passes :func:`name_problem` (``default`` when nothing is left)."""
    stem = _STEM_UNSAFE.sub("_", text).strip("._")[:MAX_NAME_LENGTH]
    stem = re.sub(r"\.{2,}", ".", stem)
    return stem if stem and name_problem(stem) is None else default
