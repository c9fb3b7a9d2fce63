"""The third-party example in docs/examples is found through its own entry points, and passes
its own conformance tests (the ones docs/plugins.md tells a plugin author to write)."""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path
from types import ModuleType

import pytest
from typer.testing import CliRunner

from dadyn import registry as reg
from dadyn.cli import app
from dadyn.folder_robot import load_robot_file
from dadyn.models.aligner import Aligner
from dadyn.robot import MissingRobotParameter

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "docs" / "examples" / "dadyn_example_robot"
SEABEE_DATA = ROOT / "docs" / "examples" / "labs" / "seabee"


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
    with pytest.raises(MissingRobotParameter) as missing:
        robot.recordings()
    assert str(missing.value) == (
        "robot 'seabee' reads its recordings from a folder: set source.params.data_dir or "
        "target.params.data_dir"
    )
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


@pytest.mark.parametrize("role", ["source", "target"])
def test_a_run_without_data_dir_names_the_key_of_its_role(
    example_installed: Path, tmp_path: Path, role: str
) -> None:
    robots = {"source": str(SEABEE_DATA), "target": str(SEABEE_DATA), role: "seabee"}
    args = ["run", "--source", robots["source"], "--target", robots["target"], "--epochs", "1"]
    res = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "run")])
    assert res.exit_code == 1
    assert res.stderr.splitlines()[-1] == (
        f"error: robot 'seabee' reads its recordings from a folder: set {role}.params.data_dir "
        f"(-o {role}.params.data_dir=...)"
    )
    assert "Traceback" not in res.output


def test_the_shipped_folder_holds_seabees_recordings(example_installed: Path) -> None:
    from dadyn_example_robot import SEABEE

    assert load_robot_file(SEABEE_DATA / "robot.toml")[0] == SEABEE
    recordings = reg.robots.create("seabee", {"data_dir": str(SEABEE_DATA)}).recordings()
    assert {r.recording_id: r.meta.split for r in recordings} == {
        "test-000": "test",
        "train-000": "train",
        "val-000": "val",
    }
    assert all(
        r.meta.robot == "seabee" and r.table[["vx", "vy", "wz"]].notna().any().all()
        for r in recordings
    )


def _readme_commands() -> list[str]:
    """The command lines of the README's bash block, without their comments."""
    text = (EXAMPLE / "README.md").read_text(encoding="utf-8")
    block = re.search(r"```bash\n(.*?)```", text, flags=re.S)
    assert block is not None, "the README has one bash block"
    return [re.sub(r"\s+#.*$", "", line) for line in block[1].splitlines() if line.strip()]


@pytest.mark.slow
@pytest.mark.docs
def test_the_readme_runs_as_written(tmp_path: Path) -> None:
    """Each README command in order from a folder that sees the repository's docs/ (as the
    repository root does); pip installs into a folder of its own from a copy of the package,
    so that neither the shared environment nor the checkout changes."""
    scratch, site, copy = tmp_path / "scratch", tmp_path / "site", tmp_path / "package"
    scratch.mkdir()
    for name in ("docs", "pyproject.toml"):
        (scratch / name).symlink_to(ROOT / name)
    shutil.copytree(EXAMPLE, copy, ignore=shutil.ignore_patterns("build", "*.egg-info"))
    before = sorted(p.relative_to(EXAMPLE) for p in EXAMPLE.rglob("*"))
    env = dict(os.environ, COLUMNS="200", MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join([str(site), str(ROOT), env.get("PYTHONPATH", "")])
    install = f"pip install --no-deps --no-build-isolation --no-index --target {site} {copy}"
    commands = _readme_commands()
    assert commands[0] == "pip install docs/examples/dadyn_example_robot"
    assert commands[-1] == "pip uninstall -y dadyn-example-robot"
    outputs = []
    for line in [install, *commands[1:-1]]:
        argv = [sys.executable, "-m", *line.split()]
        res = subprocess.run(argv, cwd=scratch, env=env, capture_output=True, text=True)
        assert res.returncode == 0, f"{line}\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
        outputs.append(res.stdout)
    listed = outputs[1]
    assert "dadyn_example_robot:SeaBee" in listed and "dadyn_example_robot.aligner" in listed
    assert "all plugins load" in outputs[3] and "3 passed" in outputs[4]
    assert "seabee → microcat (moments" in outputs[5]
    assert len(list((scratch / "runs").glob("seabee-to-microcat-moments-*/results.csv"))) == 1
    shutil.rmtree(site)
    after = subprocess.run(
        [sys.executable, "-m", "dadyn", "plugins", "list"],
        cwd=scratch,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    assert "seabee" not in after.stdout
    assert sorted(p.relative_to(EXAMPLE) for p in EXAMPLE.rglob("*")) == before
