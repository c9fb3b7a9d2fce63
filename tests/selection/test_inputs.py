"""A run's selection inputs: what they hold, and that computing them moves no number of the
run's table."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import torch

from dadyn.data.dataset import build_dataset
from dadyn.experiment import MODELS, ZERO_SHOT, ExperimentConfig, run_experiment
from dadyn.experiment import run as run_module
from dadyn.experiment.selection_inputs import MAX_SELECTION_WINDOWS
from dadyn.selection import SCORES, model_scores
from tests.method.toy import toy_robot_recordings


@pytest.mark.slow
def test_selection_inputs_and_an_unchanged_table(monkeypatch) -> None:
    data = build_dataset(
        toy_robot_recordings("ucat", gain=2.0, seed=1),
        toy_robot_recordings("microcat", gain=1.0, seed=2),
        source_name="ucat",
        target_name="microcat",
    )
    config = ExperimentConfig.model_validate({"train": {"epochs": 1, "batch_size": 128}})
    res = run_experiment(config, data=data)
    arrays = res.selection_inputs
    val = data.source.splits["val"].labelled()
    n_val = min(len(val), MAX_SELECTION_WINDOWS)
    n_tt = min(len(data.target.splits["train"]), MAX_SELECTION_WINDOWS)
    assert arrays["source_val/inputs"].shape == (n_val, 2 * data.n_features)
    assert arrays["target_train/latents"].shape[0] == n_tt
    for model in MODELS:
        assert arrays[f"source_val/pred/{model}"].shape == (n_val, 3)
        assert arrays[f"target_train/pred/{model}"].shape == (n_tt, 3)
    if len(val) <= MAX_SELECTION_WINDOWS:
        np.testing.assert_array_equal(arrays["source_val/labels"], val.y().numpy())
        x = val.x().numpy().astype(np.float64)
        summary = np.concatenate([x.mean(1), x.std(1, ddof=1)], 1)
        np.testing.assert_allclose(arrays["source_val/inputs"], summary, rtol=1e-4, atol=1e-5)
    scores = model_scores(arrays, ZERO_SHOT, seed=0)
    assert all(np.isfinite(scores[s]) for s in SCORES)

    monkeypatch.setattr(run_module, "selection_inputs", lambda *a, **k: {})
    torch.manual_seed(123)
    bare = run_experiment(config, data=data)
    assert bare.selection_inputs == {}
    pd.testing.assert_frame_equal(bare.table, res.table)
    pd.testing.assert_frame_equal(bare.per_recording, res.per_recording)
