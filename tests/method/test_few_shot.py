"""Few-shot rows: early-stopped fine-tunes, the weighted loss, and the named row lists."""

from __future__ import annotations

import json

import pytest
import torch
from torch.nn import functional as F

import dadyn.train
from dadyn.experiment import (
    ADAPTED,
    AE_TARGET_HEAD,
    BASELINE_ROWS,
    FEW_SHOT_ROWS,
    FINE_TUNED,
    HEAD_FINE_TUNED,
    JOINT_UP_WEIGHTED,
    PAPER_ROWS,
    SOURCE_ONLY,
    ExperimentConfig,
    FineTuneRow,
    Results,
    SupervisedRow,
    TargetLabels,
    resolve_rows,
    run_experiment,
)
from dadyn.models.baseline import Regressor
from dadyn.registry import registry
from dadyn.report.run_folder import write_run
from dadyn.train import (
    EarlyStopping,
    FineTune,
    TrainConfig,
    train_regressor,
    weighted_mse,
)


def _regressor(data) -> Regressor:
    torch.manual_seed(0)
    enc = registry("encoders").create(
        "cnn", {"dense": False}, n_features=data.n_features, window=50
    )
    return Regressor(enc)


@pytest.mark.slow
def test_early_stopping_keeps_the_best_validation_epoch(toy_data) -> None:
    """Few training windows overfit: training stops two epochs after the best validation
    epoch, and the model ends with that epoch's weights."""
    train = toy_data.target.splits["train"].subset(torch.arange(60))
    val = toy_data.target.splits["val"]
    model = _regressor(toy_data)
    cfg = TrainConfig(epochs=40, batch_size=32, lr=1e-2)
    history, scaler = train_regressor(
        model, [train], cfg, seed=0, tune=FineTune(early_stopping=EarlyStopping([val], 2))
    )
    scores = history.losses["val_mse"]
    best = min(range(len(scores)), key=scores.__getitem__)
    assert len(scores) == len(history.losses["mse"]) == best + 3 < 40
    lab = val.labelled()
    with torch.no_grad():
        got = F.mse_loss(model(lab.x()), scaler.forward(lab.y())).item()
    assert got == pytest.approx(scores[best], rel=1e-5)


def test_early_stopping_without_validation_labels_is_refused(toy_data) -> None:
    val = toy_data.target.splits["val"]
    empty = val.subset(torch.zeros(len(val), dtype=torch.bool))
    with pytest.raises(ValueError, match="early stopping needs labelled validation windows"):
        train_regressor(
            _regressor(toy_data),
            [toy_data.target.splits["train"]],
            TrainConfig(epochs=1),
            seed=0,
            tune=FineTune(early_stopping=EarlyStopping([empty])),
        )


def test_the_weighted_loss_counts_a_window_as_often_as_its_weight() -> None:
    gen = torch.Generator().manual_seed(0)
    pred, goal = torch.randn(5, 3, generator=gen), torch.randn(5, 3, generator=gen)
    ones = torch.ones(5)
    torch.testing.assert_close(weighted_mse(pred, goal, ones), F.mse_loss(pred, goal))
    twice = torch.tensor([1.0, 1.0, 2.0, 1.0, 3.0])
    rep = torch.tensor([0, 1, 2, 2, 3, 4, 4, 4])
    torch.testing.assert_close(weighted_mse(pred, goal, twice), F.mse_loss(pred[rep], goal[rep]))


def test_weights_are_checked_against_trains_on() -> None:
    with pytest.raises(ValueError, match="one positive number per trains_on robot"):
        SupervisedRow("x", ("source", "target"), weights=(1.0,))
    with pytest.raises(ValueError, match="one positive number per trains_on robot"):
        SupervisedRow("x", ("target",), weights=(0.0,))


def test_a_fine_tune_trains_at_its_scaled_learning_rate(toy_data, monkeypatch) -> None:
    """The pre-training runs at ``train.lr``, the fine-tune at ``lr_scale`` times it."""
    rates: list[float] = []
    make_adam = dadyn.train.make_adam

    def recording(groups, lr):
        rates.append(lr)
        return make_adam(groups, lr)

    monkeypatch.setattr(dadyn.train, "make_adam", recording)
    cfg = ExperimentConfig(
        train=TrainConfig(epochs=1, batch_size=128, lr=2e-3),
        target_labels=TargetLabels(minutes=0.3, val_minutes=0.2),
    )
    row = FineTuneRow("ft", ("target",), lr_scale=0.25)
    res = run_experiment(cfg, data=toy_data, rows=(row,))
    assert list(res.table["model"]) == ["ft"]
    assert rates == [pytest.approx(2e-3), pytest.approx(5e-4)]


@pytest.mark.parametrize("scale", [0.0, -1.0, float("nan"), float("inf")])
def test_a_fine_tune_needs_a_positive_learning_rate_scale(scale: float) -> None:
    with pytest.raises(ValueError, match="lr_scale must be a positive number"):
        FineTuneRow("ft", ("target",), lr_scale=scale)


def test_the_row_lists_are_defined_once() -> None:
    assert resolve_rows("paper") == PAPER_ROWS
    assert resolve_rows("all") == PAPER_ROWS + FEW_SHOT_ROWS + BASELINE_ROWS
    assert resolve_rows("few-shot,paper,few-shot") == FEW_SHOT_ROWS + PAPER_ROWS
    assert ExperimentConfig().rows == "paper"
    assert [r.name for r in FEW_SHOT_ROWS] == [
        HEAD_FINE_TUNED,
        FINE_TUNED,
        AE_TARGET_HEAD,
        JOINT_UP_WEIGHTED,
        ADAPTED,
    ]


@pytest.fixture(scope="module")
def few_shot(toy_data) -> Results:
    cfg = ExperimentConfig(
        train=TrainConfig(epochs=3, batch_size=128),
        rows="all",
        target_labels=TargetLabels(minutes=0.3, val_minutes=0.2),
    )
    return run_experiment(cfg, data=toy_data)


@pytest.mark.slow
def test_all_rows_run_under_a_budget(few_shot) -> None:
    rows = PAPER_ROWS + FEW_SHOT_ROWS + BASELINE_ROWS
    assert list(few_shot.table["model"]) == [r.name for r in rows]
    for spec in rows:
        got = few_shot.table[few_shot.table["model"] == spec.name]
        for c in ("vx", "vy", "wz"):
            assert got[f"rmse_{c}"].notna().all() == (c in spec.predicts), (spec.name, c)


@pytest.mark.slow
def test_head_fine_tune_changes_the_head_only(few_shot) -> None:
    """Both fine-tunes start from the source-only network: the head-only one keeps its
    encoder; the whole-network one moves it."""
    base, head, whole = (few_shot.weights[n] for n in (SOURCE_ONLY, HEAD_FINE_TUNED, FINE_TUNED))
    for key in base:
        if key.startswith("encoder."):
            torch.testing.assert_close(head[key], base[key], rtol=0, atol=0)
    assert not torch.equal(head["out.weight"], base["out.weight"])
    assert any(not torch.equal(whole[k], base[k]) for k in base if k.startswith("encoder."))


@pytest.mark.slow
def test_fine_tunes_report_their_best_validation_epoch(few_shot) -> None:
    for name in (HEAD_FINE_TUNED, FINE_TUNED):
        scores = few_shot.histories[name].losses["val_mse"]
        best = min(range(len(scores)), key=scores.__getitem__) + 1
        assert few_shot.diagnostics[name] == {"epoch": float(best)}


@pytest.mark.slow
def test_the_run_folder_records_the_budget_and_the_rows(few_shot, tmp_path) -> None:
    write_run(few_shot, tmp_path / "run")
    payload = json.loads((tmp_path / "run" / "results.json").read_text())
    assert [m["model"] for m in payload["models"]] == list(few_shot.table["model"])
    budget = payload["dataset"]["label_budget"]
    assert budget == few_shot.dataset_summary["label_budget"]
    assert sum(s["samples"] for s in budget["train"]["segments"]) == 900
    assert sum(s["samples"] for s in budget["val"]["segments"]) == 600
