"""A comparison of mmd and none on the toy robots (2 seeds, 1 epoch), shared by the package."""

from __future__ import annotations

from pathlib import Path

import pytest

from dadyn.cli import app
from dadyn.data.io import write_recording
from tests.compare.toy import compare_args, runner
from tests.method.toy import toy_robot_recordings


@pytest.fixture(scope="package")
def data_dirs(tmp_path_factory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("robots")
    dirs = []
    for name, gain, seed in (("ucat", 2.0, 1), ("microcat", 1.0, 2)):
        folder = root / name
        folder.mkdir()
        for r in toy_robot_recordings(name, gain=gain, seed=seed):
            write_recording(r, folder / f"{r.recording_id}.parquet")
        dirs.append(folder)
    return dirs[0], dirs[1]


@pytest.fixture(scope="package")
def compared(data_dirs, tmp_path_factory) -> tuple[Path, str]:
    out = tmp_path_factory.mktemp("compare") / "cmp"
    res = runner.invoke(app, compare_args(data_dirs, out), env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    return out, res.stdout
