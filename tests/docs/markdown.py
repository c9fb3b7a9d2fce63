"""The fenced blocks of the README and ``docs/*.md``, with the directives that say how the
docs tier runs them.

A block tagged ``bash`` or ``python`` is run; a ``console`` block is a transcript whose
``$ `` lines are run and whose other lines must appear in what they print (whitespace aside);
every other tag (``text``, ``toml``, ...) is shown, not run. A directive is an HTML comment
on the line just above a fence, invisible where the page is rendered:

- ``<!-- docs: skip: REASON -->``: a command block that cannot run here (a cluster, a robot);
- ``<!-- docs: exit N -->``: the block's last command exits with status ``N`` (an error the
  page shows);
- ``<!-- docs: file PATH -->``: the block's text is written to ``PATH`` in the scratch folder
  (a mapping or a plugin module that the next commands use), not run.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGES = (ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")))
RUN = frozenset({"bash", "python", "console"})

_FENCE = re.compile(r"^(?P<indent>\s*)(?P<ticks>`{3,})(?P<info>[^`]*)$")
_DIRECTIVE = re.compile(r"^\s*<!--\s*docs:\s*(?P<body>.*?)\s*-->\s*$")
_FORMS = {
    "skip": re.compile(r"skip:\s*(?P<value>\S.*)"),
    "exit": re.compile(r"exit\s+(?P<value>\d+)"),
    "file": re.compile(r"file\s+(?P<value>\S+)"),
}


@dataclass(frozen=True)
class Block:
    """One fenced block: where it is, its tag, its text and its directive."""

    page: Path
    line: int
    lang: str
    text: str
    directive: str | None = None
    value: str | None = None

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"

    def transcript(self) -> tuple[str, str]:
        """A ``console`` block's commands (as one script) and the output it shows."""
        commands: list[str] = []
        shown: list[str] = []
        continued = False
        for line in self.text.splitlines():
            if continued or line.startswith("$ "):
                commands.append(line if continued else line[2:])
                continued = line.endswith("\\")
            else:
                shown.append(line)
        return "\n".join(commands) + "\n", "\n".join(shown)

    @property
    def runs(self) -> bool:
        return self.lang in RUN and self.directive not in ("skip", "file")


def parse_directive(comment: str) -> tuple[str, str] | None:
    """``(kind, value)`` of a ``<!-- docs: ... -->`` line, None for another line.

    Raises
    ------
    ValueError
        A docs comment that is no known directive.
    """
    m = _DIRECTIVE.match(comment)
    if m is None:
        return None
    for kind, form in _FORMS.items():
        found = form.fullmatch(m["body"])
        if found:
            return kind, found["value"]
    raise ValueError(f"unknown docs directive {m['body']!r}: use skip: REASON, exit N, file PATH")


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of ``page`` in order (a fence's info string's first word is its tag).

    Raises
    ------
    ValueError
        A fence that is never closed, or an unknown directive.
    """
    lines = page.read_text(encoding="utf-8").splitlines()
    found: list[Block] = []
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if m is None:
            i += 1
            continue
        ticks, indent = m["ticks"], len(m["indent"])
        end = next(
            (j for j in range(i + 1, len(lines)) if lines[j].strip() == ticks),
            None,
        )
        if end is None:
            raise ValueError(f"{page.relative_to(ROOT)}:{i + 1}: a fence that is never closed")
        body = "\n".join(ln[indent:] for ln in lines[i + 1 : end])
        directive = parse_directive(lines[i - 1]) if i > 0 else None
        kind, value = directive if directive else (None, None)
        lang = (m["info"].split() or [""])[0]
        found.append(Block(page, i + 1, lang, body + "\n", kind, value))
        i = end + 1
    return found


_COMMAND = re.compile(r"(\$ )?(dadyn|python3?|\.venv/bin/\S+|make|pip|bash|ray)\b")
_LIST_ITEM = re.compile(r"\s*([-*+]|\d+\.)\s")


def indented_commands(page: Path) -> list[str]:
    """Where ``page`` has an indented code block (four spaces after a blank line, outside a
    fence and a list) that starts with a command: such a block would not run in the docs
    tier, so it must be fenced."""
    lines = page.read_text(encoding="utf-8").splitlines()
    found, fenced, in_list = [], False, False
    for i, line in enumerate(lines):
        if _FENCE.match(line):
            fenced = not fenced
            continue
        if fenced:
            continue
        if _LIST_ITEM.match(line):
            in_list = True
        elif line.strip() and not line.startswith(" "):
            in_list = False
        starts_block = i > 0 and not lines[i - 1].strip() and line.startswith("    ")
        if starts_block and not in_list and _COMMAND.match(line.strip()):
            found.append(f"{page.relative_to(ROOT)}:{i + 1}")
    return found
