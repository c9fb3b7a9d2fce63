"""The shape rules of the core package: it never imports a plugin, and its functions are short."""

from __future__ import annotations

import ast
from importlib.metadata import entry_points
from pathlib import Path

from dadyn.registry import GROUPS

CORE = Path(__file__).resolve().parents[1] / "dadyn"
MAX_LINES = 80
EXEMPT = {("sim/integrate.py", "rhs"), ("sim/integrate.py", "simulate_kernel")}
"""The simulator's numba kernels: one compiled function each, on purpose."""


def _plugin_packages() -> set[str]:
    """Top-level packages that entry points of dadyn's groups point into, other than dadyn."""
    tops = {
        ep.value.split(":")[0].split(".")[0]
        for group in GROUPS
        for ep in entry_points(group=f"dadyn.{group}")
    }
    return tops - {"dadyn"}


def _modules() -> list[tuple[Path, ast.Module]]:
    return [(p, ast.parse(p.read_text(), filename=str(p))) for p in sorted(CORE.rglob("*.py"))]


def test_the_plugin_packages_are_found() -> None:
    assert {
        "dadyn_aligners",
        "dadyn_scalers",
        "dadyn_executors",
        "dadyn_ucat",
        "dadyn_microcat",
    } <= _plugin_packages()


def test_the_core_never_imports_a_plugin_package() -> None:
    plugins = _plugin_packages()
    offenders = []
    for path, tree in _modules():
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            else:
                continue
            if any(n.split(".")[0] in plugins for n in names):
                offenders.append(f"{path.relative_to(CORE.parent)}:{node.lineno}")
    assert offenders == []


def test_no_core_function_is_longer_than_80_lines() -> None:
    long = []
    for path, tree in _modules():
        rel = path.relative_to(CORE).as_posix()
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = (node.end_lineno or node.lineno) - node.lineno + 1
                if n > MAX_LINES and (rel, node.name) not in EXEMPT:
                    long.append(f"{rel}:{node.lineno} {node.name} ({n} lines)")
    assert long == []
