"""The third-party example in docs/examples is found through its own entry points, and passes
its own conformance tests (the ones docs/plugins.md tells a plugin author to write)."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path
from types import ModuleType

import pytest

from dadyn import registry as reg
from dadyn.models.aligner import Aligner

EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "dadyn_example_robot"


@pytest.fixture
def example_installed(fake_dist) -> Path:
    """The example's entry points, as its pyproject declares them, in a dist-info folder."""
    meta = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())["project"]
    root = fake_dist(meta["name"], meta["entry-points"], version=meta["version"])
    sys.path.insert(0, str(EXAMPLE / "src"))
    yield root
    sys.path.remove(str(EXAMPLE / "src"))
    for name in [m for m in sys.modules if m.split(".")[0] == "dadyn_example_robot"]:
        sys.modules.pop(name)


def _example_tests() -> ModuleType:
    path = EXAMPLE / "tests" / "test_conformance.py"
    spec = importlib.util.spec_from_file_location("example_conformance", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_example_is_listed_and_loads(example_installed: Path) -> None:
    infos = {i.name: i for i in reg.robots.infos()}
    assert infos["seabee"].distribution == "dadyn-example-robot"
    robot = reg.robots.create("seabee")
    d = robot.descriptor()
    assert d.name == "seabee" and d.n_fins == 4
    with pytest.raises(ValueError, match=re.escape("set robot.params.data_dir")):
        robot.recordings()
    aligners = {i.name: i for i in reg.aligners.infos()}
    assert aligners["moments"].target == "dadyn_example_robot.aligner:MomentAligner"
    assert issubclass(reg.aligners.load("moments"), Aligner)


def test_example_passes_its_own_conformance_tests(example_installed: Path, tmp_path: Path) -> None:
    tests = _example_tests()
    names = sorted(n for n in dir(tests) if n.startswith("test_"))
    assert names == [
        "test_the_aligner_conforms",
        "test_the_robot_meets_the_plugin_contract",
        "test_the_robot_reads_its_recordings",
    ]
    tests.test_the_robot_meets_the_plugin_contract()
    tests.test_the_robot_reads_its_recordings(tmp_path)
    tests.test_the_aligner_conforms()


def test_the_conformance_check_catches_a_broken_aligner(example_installed: Path) -> None:
    from dadyn_example_robot.aligner import MomentAligner

    from dadyn.testing import check_aligner

    class Detached(MomentAligner):
        name = "detached"

        def forward(self, z_source, z_target, *, progress=0.0):
            return super().forward(z_source.detach(), z_target.detach())

    with pytest.raises(AssertionError, match="sends no gradient"):
        check_aligner(Detached)


@pytest.mark.slow
def test_example_in_cli_subprocess(example_installed: Path) -> None:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(example_installed), str(EXAMPLE / "src"), env.get("PYTHONPATH", "")]
    )
    env["COLUMNS"] = "200"
    out = subprocess.run(
        [sys.executable, "-m", "dadyn", "plugins", "list"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    line = next(ln for ln in out.splitlines() if "seabee" in ln)
    assert "dadyn-example-robot" in line
    assert "dadyn_example_robot:SeaBee" in line
    assert "ucat" in out and "microcat" in out
    moments = next(ln for ln in out.splitlines() if " moments " in ln)
    assert "dadyn_example_robot.aligner:MomentAligner" in moments


def test_the_guide_shows_the_example_as_it_is() -> None:
    """docs/plugins.md quotes the example's aligner and conformance tests verbatim."""
    guide = (EXAMPLE.parents[1] / "plugins.md").read_text()
    aligner = (EXAMPLE / "src" / "dadyn_example_robot" / "aligner.py").read_text()
    quoted = aligner[aligner.index("class MomentConfig") :]
    assert quoted in guide
    tests = (EXAMPLE / "tests" / "test_conformance.py").read_text()
    for name in ("test_the_robot_meets_the_plugin_contract", "test_the_aligner_conforms"):
        start = tests.index(f"def {name}")
        end = tests.find("\ndef ", start + 1)
        body = tests[start:end].rstrip() if end != -1 else tests[start:].rstrip()
        assert body in guide, name
