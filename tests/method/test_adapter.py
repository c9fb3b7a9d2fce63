"""The few-shot residual-adapter row: a frozen source-only network, adapted on target labels."""

from __future__ import annotations

import pytest
import torch

from dadyn.experiment import (
    ADAPTED,
    SOURCE_ONLY,
    AdapterRow,
    ExperimentConfig,
    SupervisedRow,
    TargetLabels,
    resolve_rows,
    run_experiment,
)
from dadyn.train import TrainConfig


def test_an_adapter_without_target_labels_is_refused() -> None:
    with pytest.raises(ValueError, match=r"row 'a': an adapter learns from target labels"):
        AdapterRow("a", ("source",))


def test_the_adapter_is_a_few_shot_row() -> None:
    assert ADAPTED in [r.name for r in resolve_rows("few-shot")]


def _run(toy_data, minutes: float):
    cfg = ExperimentConfig(
        train=TrainConfig(epochs=2, batch_size=128),
        target_labels=TargetLabels(minutes=minutes, val_minutes=0.2),
    )
    rows = [
        SupervisedRow(SOURCE_ONLY, ("source",), seed_offset=3),
        AdapterRow(ADAPTED, ("target",)),
    ]
    return run_experiment(cfg, data=toy_data, rows=rows)


def test_the_adapter_keeps_the_source_only_network(toy_data) -> None:
    res = _run(toy_data, 0.3)
    base, adapted = res.weights[SOURCE_ONLY], res.weights[ADAPTED]
    for key, value in base.items():
        torch.testing.assert_close(adapted[f"base.{key}"], value, rtol=0, atol=0)
    assert not torch.equal(adapted["gain"], torch.ones_like(adapted["gain"]))
    assert res.table.set_index("model").loc[ADAPTED, "rmse_vx"] > 0
    assert "epoch" in res.diagnostics[ADAPTED]


def test_without_target_minutes_the_adapter_is_skipped(toy_data) -> None:
    res = _run(toy_data, 0)
    assert list(res.table["model"]) == [SOURCE_ONLY]
    assert ADAPTED in res.dataset_summary["skipped_rows"]
