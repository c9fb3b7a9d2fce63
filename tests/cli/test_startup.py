"""The command line starts without the numerical stack: ``import dadyn.cli``, ``dadyn --help``,
``dadyn import --help`` and the help of the commands that read the experiment config's field
descriptions (``run``, ``compare``, ``curve``) import none of the heavy modules (asserted on
the modules a fresh interpreter imports, not on a time)."""

from __future__ import annotations

import subprocess
import sys

import pytest

HEAVY = (
    "torch",
    "numpy",
    "pandas",
    "scipy",
    "matplotlib",
    "sklearn",
    "pyarrow",
    "onnx",
    "onnxruntime",
    "ray",
)


def _imported(*args: str) -> set[str]:
    """Every module a fresh ``python -X importtime ARGS`` imports."""
    res = subprocess.run(
        [sys.executable, "-X", "importtime", *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    return {
        line.rsplit("|", 1)[1].strip()
        for line in res.stderr.splitlines()
        if line.startswith("import time:") and line.count("|") == 2
    }


@pytest.mark.parametrize(
    "args",
    [
        ("-c", "import dadyn.cli"),
        ("-m", "dadyn", "--help"),
        ("-m", "dadyn", "import", "--help"),
        ("-m", "dadyn", "import", "csv", "--help"),
        ("-m", "dadyn", "run", "--help"),
        ("-m", "dadyn", "compare", "--help"),
        ("-m", "dadyn", "curve", "--help"),
    ],
    ids=[
        "import dadyn.cli",
        "dadyn --help",
        "dadyn import --help",
        "dadyn import csv --help",
        "dadyn run --help",
        "dadyn compare --help",
        "dadyn curve --help",
    ],
)
def test_the_command_line_starts_without_the_numerical_stack(args: tuple[str, ...]) -> None:
    modules = _imported(*args)
    assert "dadyn.cli" in modules
    assert sorted(m for m in modules if m.split(".")[0] in HEAVY) == []


def test_the_check_sees_a_heavy_import() -> None:
    modules = _imported("-c", "import dadyn.cli, dadyn.importers.pipeline")
    assert {"numpy", "pandas", "scipy"} <= modules
