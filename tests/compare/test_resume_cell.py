"""A compare cell interrupted mid-training resumes from its checkpoints to the same numbers."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

import dadyn.train
from dadyn.checkpoint import CHECKPOINT_DIR
from dadyn.compare.execute import _run_cell
from dadyn.experiment import ExperimentConfig, load_dataset, resolve_config, run_experiment

pytestmark = pytest.mark.slow


def _config(data_dirs) -> ExperimentConfig:
    return resolve_config(
        ExperimentConfig.model_validate(
            {
                "source": {"name": "ucat", "params": {"data_dir": str(data_dirs[0])}},
                "target": {"name": "microcat", "params": {"data_dir": str(data_dirs[1])}},
                "train": {"epochs": 2, "batch_size": 128},
            }
        )
    )


def test_an_interrupted_cell_resumes_to_the_uninterrupted_numbers(
    data_dirs, tmp_path: Path, monkeypatch
) -> None:
    config = _config(data_dirs)
    datasets = {}
    fresh, resumed = tmp_path / "fresh", tmp_path / "resumed"
    for folder in (fresh, resumed):
        folder.mkdir()
    _run_cell(config.model_dump(mode="json"), str(fresh), datasets)

    check = dadyn.train._check
    trained: list[tuple[str, int]] = []

    def interrupting(name: str, value: torch.Tensor, stage: str, epoch: int, step: int) -> None:
        if (stage, epoch) == ("autoencoder", 1):
            raise KeyboardInterrupt
        check(name, value, stage, epoch, step)

    monkeypatch.setattr(dadyn.train, "_check", interrupting)
    with pytest.raises(KeyboardInterrupt):
        run_experiment(config, data=load_dataset(config), checkpoint_dir=resumed / CHECKPOINT_DIR)
    assert (resumed / CHECKPOINT_DIR / "autoencoder.pt").is_file()

    def counting(name: str, value: torch.Tensor, stage: str, epoch: int, step: int) -> None:
        if step == 0 and name in ("L_recon", "L_mse"):
            trained.append((stage, epoch))
        check(name, value, stage, epoch, step)

    monkeypatch.setattr(dadyn.train, "_check", counting)
    _run_cell(config.model_dump(mode="json"), str(resumed), datasets)
    assert trained == [("autoencoder", 1)]
    for name in ("results.csv", "results_per_recording.csv"):
        assert (resumed / name).read_bytes() == (fresh / name).read_bytes()
    assert not (resumed / CHECKPOINT_DIR).exists()
