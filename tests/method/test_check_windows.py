"""The window-count check runs for every caller of run_experiment, not only ``dadyn run``."""

from __future__ import annotations

import pytest

from dadyn.data.dataset import build_dataset
from dadyn.data.windows import WindowConfig
from dadyn.errors import DadynError
from dadyn.experiment import ExperimentConfig, run_experiment
from dadyn.experiment.run import MIN_TRAIN_WINDOWS, SmallBatchWarning, check_windows
from dadyn.train import TrainConfig


def test_too_few_training_windows_are_refused_before_any_row_trains(toy_recordings) -> None:
    window = WindowConfig(stride=1000)
    src, tgt = toy_recordings
    data = build_dataset(src, tgt, window=window, source_name="ucat", target_name="microcat")
    n = len(data.source.splits["train"])
    assert n < MIN_TRAIN_WINDOWS
    cfg = ExperimentConfig(window=window, rows="baselines")
    with pytest.raises(DadynError, match=f"leaves {n} training windows of ucat, fewer than 16"):
        run_experiment(cfg, data=data)


def test_fewer_windows_than_a_batch_is_a_warning_per_robot(toy_data) -> None:
    n_src = len(toy_data.source.splits["train"])
    n_tgt = len(toy_data.target.splits["train"])
    cfg = ExperimentConfig(train=TrainConfig(batch_size=max(n_src, n_tgt) + 1))
    with pytest.warns(SmallBatchWarning) as caught:
        check_windows(cfg, toy_data)
    got = [str(w.message) for w in caught]
    assert [f"leaves {n_src} training windows of ucat" in got[0],
            f"leaves {n_tgt} training windows of microcat" in got[1]] == [True, True]  # fmt: skip
