"""The built-in aligners live in one plugin package, which the core package never imports."""

from __future__ import annotations

import ast
from pathlib import Path

from dadyn import registry as reg

CORE = Path(__file__).resolve().parents[2] / "dadyn"
BUILT_IN = {"mmd", "coral", "kl", "dann", "none"}


def test_the_built_in_aligners_are_entry_points_into_dadyn_aligners() -> None:
    infos = {i.name: i for i in reg.aligners.infos() if i.name in BUILT_IN}
    assert set(infos) == BUILT_IN
    for name, info in infos.items():
        assert info.source == "entry-point"
        assert info.target.startswith(f"dadyn_aligners.{name}:"), info.target
        assert reg.aligners.load(name).__module__ == f"dadyn_aligners.{name}"


def test_the_core_never_imports_the_aligner_plugins() -> None:
    offenders = []
    for path in sorted(CORE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            if any(n.split(".")[0] == "dadyn_aligners" for n in names):
                offenders.append(f"{path.relative_to(CORE.parent)}:{node.lineno}")
    assert offenders == []
