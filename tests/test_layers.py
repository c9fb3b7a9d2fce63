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


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(CORE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imported(name: str, path: Path, tree: ast.Module, known: set[str]) -> set[str]:
    """The dadyn modules ``tree`` imports when it is itself imported (module level, outside
    ``if TYPE_CHECKING``), each with the packages above it, whose ``__init__`` runs first."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(body: list[ast.stmt]) -> None:
        for node in body:
            if isinstance(node, ast.If):
                visit(node.orelse if _is_type_checking(node.test) else node.body + node.orelse)
            elif isinstance(node, ast.Try):
                visit(node.body + node.orelse + node.finalbody)
                for handler in node.handlers:
                    visit(handler.body)
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                module = (
                    (f"{base}.{node.module}" if node.module else base)
                    if node.level
                    else (node.module or "")
                )
                found.add(module)
                found.update(f"{module}.{a.name}" for a in node.names)

    visit(tree.body)
    edges: set[str] = set()
    for module in found:
        while module and module not in known:
            module = module.rpartition(".")[0]
        while module:
            if module != name and not name.startswith(module + "."):
                edges.add(module)
            module = module.rpartition(".")[0]
    return edges


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def strong(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return cycles


def test_the_cycle_finder_finds_a_cycle_through_a_package() -> None:
    graph = {"a": {"a.b"}, "a.b": {"c"}, "c": {"a"}, "d": {"c"}}
    assert import_cycles(graph) == [["a", "a.b", "c"]]
    assert import_cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_among_dadyn_modules() -> None:
    modules = {_module_name(path): (path, tree) for path, tree in _modules()}
    known = set(modules)
    graph = {name: _imported(name, path, tree, known) for name, (path, tree) in modules.items()}
    assert graph["dadyn.compare.execute"] >= {"dadyn.compare.outputs", "dadyn.compare.analyse"}
    assert import_cycles(graph) == []
