"""The ensemble as the baselines' encoder: every supervised row gives a std, and a resumed
stage draws the same gain augmentation as an uninterrupted one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from dadyn.checkpoint import CHECKPOINT_DIR
from dadyn.experiment import (
    JOINT_SUPERVISED,
    PAPER_ROWS,
    ExperimentConfig,
    SupervisedRow,
    run_experiment,
)
from dadyn.train import TrainConfig
from tests.method.test_resume import Events

CONFIG = ExperimentConfig(
    train=TrainConfig(epochs=2, batch_size=128),
    baseline_encoder={"name": "deepvl", "params": {"members": 2, "hidden": 4, "layers": 1}},
)
ROWS = [SupervisedRow(JOINT_SUPERVISED, ("source", "target"), seed_offset=2)]


def test_every_supervised_row_gives_a_std(toy_data) -> None:
    rows = [r for r in PAPER_ROWS if isinstance(r, SupervisedRow)]
    res = run_experiment(
        CONFIG.model_copy(update={"train": TrainConfig(epochs=1)}), data=toy_data, rows=rows
    )
    assert set(res.stds) == {r.name for r in rows} == set(res.sizes)
    for row in rows:
        for rid, std in res.stds[row.name].items():
            assert std.shape == res.predictions[row.name][rid].shape and (std > 0).all()


@pytest.mark.slow
def test_a_resumed_ensemble_ends_as_an_uninterrupted_one(toy_data, tmp_path: Path) -> None:
    want = run_experiment(CONFIG, data=toy_data, rows=ROWS)
    folder = tmp_path / CHECKPOINT_DIR
    with pytest.raises(KeyboardInterrupt):
        run_experiment(
            CONFIG,
            data=toy_data,
            rows=ROWS,
            reporter=Events(JOINT_SUPERVISED, 1),
            checkpoint_dir=folder,
        )
    got = run_experiment(CONFIG, data=toy_data, rows=ROWS, checkpoint_dir=folder)
    for key, tensor in want.weights[JOINT_SUPERVISED].items():
        assert torch.equal(got.weights[JOINT_SUPERVISED][key], tensor), key
    for rid, std in want.stds[JOINT_SUPERVISED].items():
        np.testing.assert_array_equal(got.stds[JOINT_SUPERVISED][rid], std)
