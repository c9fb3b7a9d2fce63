"""The third-party example in docs/examples is found through its own entry point."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from dadyn import registry as reg

EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "dadyn_example_robot"


@pytest.fixture
def example_installed(fake_dist) -> Path:
    """The example's entry points, as its pyproject declares them, in a dist-info folder."""
    meta = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())["project"]
    root = fake_dist(meta["name"], meta["entry-points"], version=meta["version"])
    sys.path.insert(0, str(EXAMPLE / "src"))
    yield root
    sys.path.remove(str(EXAMPLE / "src"))
    sys.modules.pop("dadyn_example_robot", None)


def test_example_is_listed_and_loads(example_installed: Path) -> None:
    infos = {i.name: i for i in reg.robots.infos()}
    assert infos["seabee"].distribution == "dadyn-example-robot"
    robot = reg.robots.create("seabee")
    d = robot.descriptor()
    assert d.name == "seabee" and d.n_fins == 4
    with pytest.raises(ValueError, match=re.escape("set robot.params.data_dir")):
        robot.recordings()


def test_example_in_cli_subprocess(example_installed: Path) -> None:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(example_installed), str(EXAMPLE / "src"), env.get("PYTHONPATH", "")]
    )
    env["COLUMNS"] = "200"
    out = subprocess.run(
        [sys.executable, "-m", "dadyn", "plugins", "list", "robots"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    line = next(ln for ln in out.splitlines() if "seabee" in ln)
    assert "dadyn-example-robot" in line
    assert "dadyn_example_robot:SeaBee" in line
    assert "ucat" in out and "microcat" in out
