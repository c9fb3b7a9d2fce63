"""What the fuzz tests share: one derandomized hypothesis profile and the checks of a result.

The profile has no example database and no deadline, so that CI runs the same examples every
time on any machine; each test sets its ``max_examples`` itself.
"""

from __future__ import annotations

from typing import Any

from hypothesis import HealthCheck, settings

__all__ = ["FUZZ", "assert_located", "same"]

settings.register_profile(
    "dadyn-fuzz",
    derandomize=True,
    database=None,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
FUZZ = settings.get_profile("dadyn-fuzz")


def same(a: Any, b: Any) -> bool:
    """Equal values of the same JSON/TOML kind: ``True`` is not ``1.0``, nor ``"50"`` 50; an
    int and a float of one value are the same number."""
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, int | float) and isinstance(b, int | float):
        return a == b
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(map(same, a, b))
    return type(a) is type(b) and a == b


def assert_located(lines: list[str], sources: tuple[str, ...]) -> None:
    """Every line names one of the files (once), then a place or message; no traceback."""
    assert lines, "an error with no message"
    for line in lines:
        assert line.startswith(sources), line
        assert all(line.count(s) <= 1 for s in sources), line
        rest = line.split(": ", 1)
        assert len(rest) == 2 and rest[1].strip(), line
        assert "Traceback" not in line, line
