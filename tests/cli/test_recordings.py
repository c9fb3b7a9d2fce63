"""``dadyn recordings path``: the paths of a simulated robot's cached recordings, which a shell
passes on (``dadyn estimate m.onnx --input "$(dadyn recordings path microcat ...)"``)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.data.io import read_recording
from dadyn.sim import dataset as ds
from dadyn.sim.robot import simulated_robot

runner = CliRunner()
SHORT_PARAMS = {"minutes": 0.05, "val_minutes": 0.05, "test_minutes": 0.05}
SHORT = tuple(a for k, v in SHORT_PARAMS.items() for a in ("-o", f"{k}={v}"))
"""A dataset of 3 s recordings: one training, one validation and three test."""


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An empty cache in ``$DADYN_CACHE_DIR``."""
    monkeypatch.setenv(ds.CACHE_ENV, str(tmp_path / "env-cache"))
    return tmp_path / "env-cache" / "sim"


def invoke(*args: str):
    return runner.invoke(app, ["recordings", "path", *args], env={"COLUMNS": "80"})


def test_the_path_is_the_robots_own_recording(cache: Path) -> None:
    first = invoke("microcat", "--split", "test", "--index", "1", *SHORT)
    assert first.exit_code == 0, first.output
    path = Path(first.stdout.strip())
    assert first.stdout == f"{path}\n"
    assert path.parent.parent == cache and path.name == "test-001.parquet"
    reference = {r.recording_id: r for r in simulated_robot("microcat", SHORT_PARAMS).recordings()}
    pd.testing.assert_frame_equal(read_recording(path).table, reference["test-001"].table)
    again = invoke("microcat", "--split", "test", "--index", "1", *SHORT)
    assert again.exit_code == 0 and again.stdout == first.stdout and again.stderr == ""


def test_every_path_of_a_split_or_of_the_dataset(cache: Path) -> None:
    res = invoke("microcat", *SHORT)
    assert res.exit_code == 0, res.output
    names = [Path(line).name for line in res.stdout.splitlines()]
    assert names == [f"test-00{i}.parquet" for i in range(3)] + [
        "train-000.parquet",
        "val-000.parquet",
    ]
    assert all(Path(line).is_file() for line in res.stdout.splitlines())
    tests = invoke("microcat", "--split", "test", *SHORT).stdout.splitlines()
    assert tests == res.stdout.splitlines()[:3]


def test_another_dataset_is_another_folder(cache: Path, tmp_path: Path) -> None:
    base = Path(invoke("microcat", "--split", "val", *SHORT).stdout.strip())
    seeded = Path(invoke("microcat", "--split", "val", *SHORT, "-o", "seed=1").stdout.strip())
    assert base.parent != seeded.parent and seeded.parent.parent == cache
    assert not read_recording(base).table.equals(read_recording(seeded).table)
    own = invoke("microcat", "--split", "val", *SHORT, "-o", f"cache_dir={tmp_path / 'own'}")
    assert own.exit_code == 0, own.output
    assert Path(own.stdout.strip()).parent.parent == tmp_path / "own"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ("microcat", "--split", "test", "--index", "3", *SHORT),
            "error: --index 3: robot 'microcat' has 3 test recording(s) (test-000, test-001, "
            "test-002); give 0 to 2",
        ),
        (
            ("./labs/bigbot",),
            "error: ./labs/bigbot: a robot folder; its recordings are the .parquet and .csv "
            "files there (dadyn recordings path takes a simulated robot plugin: ucat, microcat)",
        ),
        (
            ("microcat", "-o", "data_dir=logs"),
            "error: robot 'microcat' reads its recordings from data_dir='logs': they are the "
            ".parquet and .csv files there",
        ),
        (
            ("ucta",),
            "error: unknown robots plugin 'ucta'; installed: microcat, ucat. Did you mean 'ucat'?",
        ),
        (
            ("microcat", "-o", "minutse=1"),
            "robot.params.minutse: Extra inputs are not permitted (did you mean 'minutes'?)",
        ),
    ],
)
def test_bad_input_is_an_error_naming_the_fix(
    cache: Path, args: tuple[str, ...], message: str
) -> None:
    res = invoke(*args)
    assert res.exit_code == 1
    assert res.stdout == ""
    error = res.stderr[res.stderr.index("error: ") :]
    assert message in error
    assert "Traceback" not in res.output
