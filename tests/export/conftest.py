"""A tiny run folder on the toy robots, and its rows exported once per session."""

from __future__ import annotations

from pathlib import Path

import pytest

from dadyn.data.io import write_recording
from dadyn.experiment import Component, ExperimentConfig, run_experiment
from dadyn.export import export_row
from dadyn.report.run_folder import write_run
from dadyn.train import TrainConfig
from tests.method.conftest import toy_recordings  # noqa: F401

FAST = TrainConfig(epochs=1, batch_size=128)


@pytest.fixture(scope="session")
def data_dirs(tmp_path_factory, toy_recordings) -> tuple[Path, Path]:  # noqa: F811
    root = tmp_path_factory.mktemp("robots")
    folders = (root / "ucat", root / "microcat")
    for folder, recs in zip(folders, toy_recordings, strict=True):
        folder.mkdir()
        for rec in recs:
            write_recording(rec, folder / f"{rec.recording_id}.parquet")
    return folders


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory, data_dirs) -> Path:
    """A one-epoch run of the paper's rows on the toy robots, written by ``write_run``
    without its plots and reports (an export reads the results, weights and manifest)."""
    config = ExperimentConfig(
        source=Component(name="ucat", params={"data_dir": str(data_dirs[0])}),
        target=Component(name="microcat", params={"data_dir": str(data_dirs[1])}),
        train=FAST,
    )
    out = tmp_path_factory.mktemp("run") / "run"
    write_run(run_experiment(config), out, render=False)
    return out


@pytest.fixture(scope="session")
def exported(tmp_path_factory, run_dir) -> dict[tuple[str, str], Path]:
    """(row, format) → the exported file, for the zero-shot row and a supervised baseline."""
    out = tmp_path_factory.mktemp("exports")
    files = {}
    for row in ("AE source head", "source-only"):
        for fmt, suffix in (("onnx", "onnx"), ("torchscript", "pt")):
            path = out / f"{row.replace(' ', '_')}.{suffix}"
            files[(row, fmt)] = export_row(run_dir, row, fmt, path)
    return files
