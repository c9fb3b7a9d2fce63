"""A tiny run folder, made once per session, and copies of it to render into."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest

from dadyn.experiment import ExperimentConfig, Results, run_experiment
from dadyn.report.run_folder import write_run
from dadyn.train import TrainConfig
from tests.method.conftest import toy_data, toy_recordings  # noqa: F401

DERIVED = ("plots", "report.md", "report.html")
NOT_NEEDED = ("weights.pt", "results.md", "results_per_recording.csv")


@pytest.fixture(scope="session")
def truth(toy_data) -> dict[str, np.ndarray]:  # noqa: F811
    """Ground truth of each target test recording, row for row with the predictions."""
    test = toy_data.target.splits["test"].labelled().by_recording()
    return {rid: ws.y().numpy() for rid, ws in test.items()}


@pytest.fixture(scope="session")
def toy_results(toy_data, truth) -> Results:  # noqa: F811
    """One-epoch results on the toy robots, with the per-recording ground truth saved."""
    res = run_experiment(
        ExperimentConfig(train=TrainConfig(epochs=1, batch_size=128)), data=toy_data
    )
    emb = dict(res.embeddings)
    for rid, y in truth.items():
        emb.setdefault(f"labels/{rid}", y)
    return dataclasses.replace(res, embeddings=emb)


@pytest.fixture(scope="session")
def written_run(tmp_path_factory, toy_results) -> Path:
    """The folder as ``write_run`` leaves it (with its plots and reports)."""
    out = tmp_path_factory.mktemp("written") / "run"
    write_run(toy_results, out)
    return out


@pytest.fixture(scope="session")
def saved_run(tmp_path_factory, written_run) -> Path:
    """The same folder without weights and without any derived file: the saved results only."""
    out = tmp_path_factory.mktemp("saved") / "run"
    shutil.copytree(written_run, out)
    for name in (*DERIVED, *NOT_NEEDED):
        path = out / name
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink()
    return out


@pytest.fixture
def run_copy(saved_run, tmp_path) -> Path:
    """A private copy of ``saved_run`` a test may change."""
    out = tmp_path / "run"
    shutil.copytree(saved_run, out)
    return out
