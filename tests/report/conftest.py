"""A tiny run folder, made once per session, and copies of it to render into."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dadyn.data.dataset import TransferDataset, build_dataset
from dadyn.data.recording import Recording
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


HEADING_OFFSET = 0.4
"""How far the toy IMU's heading is turned from the camera's [rad]."""


def with_poses(rec: Recording) -> Recording:
    """``rec`` with a heading, camera poses and the simulator's true velocity consistent with
    its velocity labels: the heading integrates ``wz``, the poses integrate (vx, vy) rotated
    by it (forward Euler), the IMU ``yaw`` is the heading plus :data:`HEADING_OFFSET`. Like
    the simulator's 30 Hz camera there is no pose at samples 1 and 4 modulo 5, so none at the
    run's window ends (samples 49, 54, ...)."""
    t = rec.table["time"].to_numpy()
    v = rec.table[["vx", "vy", "wz"]].to_numpy()
    dt = np.diff(t, prepend=t[0])
    heading = np.cumsum(v[:, 2] * dt)
    world = np.stack(
        [v[:, 0] * np.cos(heading) - v[:, 1] * np.sin(heading),
         v[:, 0] * np.sin(heading) + v[:, 1] * np.cos(heading)], axis=1,
    )  # fmt: skip
    xy = np.vstack([np.zeros(2), np.cumsum(world[:-1] * np.diff(t)[:, None], axis=0)])
    xy[np.isin(np.arange(len(t)) % 5, (1, 4))] = np.nan
    extra = {
        "yaw": heading + HEADING_OFFSET,
        "pose_x": xy[:, 0],
        "pose_y": xy[:, 1],
        "pose_yaw": np.where(np.isfinite(xy[:, 0]), heading, np.nan),
        "true_vx": v[:, 0],
        "true_vy": v[:, 1],
        "true_wz": v[:, 2],
    }
    table = rec.table.drop(columns=[c for c in extra if c in rec.table.columns])
    return Recording(rec.meta, pd.concat([table, pd.DataFrame(extra)], axis=1))


@pytest.fixture(scope="session")
def posed_data(toy_recordings) -> TransferDataset:  # noqa: F811
    """The toy robots with camera poses on the target's test recordings (the model's features
    and labels are the same as :func:`toy_data`'s: yaw and poses are not features)."""
    src, tgt = toy_recordings
    tgt = [with_poses(r) if r.meta.split == "test" else r for r in tgt]
    return build_dataset(src, tgt, source_name="ucat", target_name="microcat")


@pytest.fixture(scope="session")
def toy_results(posed_data, truth) -> Results:
    """One-epoch results on the toy robots, with the per-recording ground truth saved."""
    res = run_experiment(
        ExperimentConfig(train=TrainConfig(epochs=1, batch_size=128)), data=posed_data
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
