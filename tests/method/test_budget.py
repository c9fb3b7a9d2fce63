"""The target's label budget: which windows keep their labels, and every row obeying it."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
import torch
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.config_file import experiment_config
from dadyn.data.dataset import TransferDataset
from dadyn.data.windows import WindowSet, label_budget
from dadyn.experiment import (
    AE_JOINT_HEAD,
    FEW_SHOT_ROWS,
    JOINT_SUPERVISED,
    PAPER_ROWS,
    SOURCE_ONLY,
    TARGET_ONLY,
    ExperimentConfig,
    FineTuneRow,
    Results,
    TargetLabels,
    apply_label_budget,
    run_experiment,
)
from dadyn.experiment.budget import check_budget
from dadyn.train import TrainConfig
from tests.method.toy import toy_cli_args

FAST = ExperimentConfig(train=TrainConfig(epochs=2, batch_size=128))
RATE = 50.0
"""The toy recordings' sample rate [Hz]."""


def _rows(*names: str):
    return [r for r in PAPER_ROWS if r.name in names]


def _bounds(ws: WindowSet) -> dict[str, tuple[int, int]]:
    """Each recording's (first, stop) sample, from its length in the toy data (1500)."""
    return {rid: (1500 * k, 1500 * (k + 1)) for k, rid in enumerate(ws.recording_ids)}


def _inside(ws: WindowSet, segments: list[dict]) -> torch.Tensor:
    """Brute force: the windows whose every sample lies inside one of ``segments``."""
    bounds = _bounds(ws)
    keep = torch.zeros(len(ws), dtype=torch.bool)
    for w in range(len(ws)):
        rid = ws.recording_ids[int(ws.recording[w])]
        first = bounds[rid][0]
        t = ws.times[int(ws.starts[w]) : int(ws.starts[w]) + ws.config.length]
        for seg in segments:
            if seg["recording"] == rid and t[0] >= seg["start_s"] and t[-1] <= seg["end_s"]:
                assert first <= int(ws.starts[w])
                keep[w] = True
    return keep


@pytest.mark.parametrize("minutes", [0.7, 0.25, 0.34])
def test_the_budget_keeps_whole_windows_of_contiguous_training_segments(
    toy_data, minutes: float
) -> None:
    ws = toy_data.target.splits["train"]
    cut, segments = label_budget(ws, minutes, seed=3)
    segs = [s.as_dict() for s in segments]
    assert sum(s["samples"] for s in segs) == math.floor(minutes * 60 * RATE)
    for s in segs:
        assert s["recording"] in ws.recording_ids
        n_times = round((s["end_s"] - s["start_s"]) * RATE) + 1
        assert n_times == s["samples"]
    keep = _inside(ws, segs)
    assert torch.equal(torch.isfinite(cut.y()).all(dim=1), keep)
    assert sum(s["windows"] for s in segs) == int(keep.sum()) == len(cut.labelled())
    torch.testing.assert_close(cut.y()[keep], ws.y()[keep])
    assert cut.samples is ws.samples and torch.equal(cut.starts, ws.starts)


def test_the_budget_is_drawn_by_the_seed(toy_data) -> None:
    ws = toy_data.target.splits["train"]

    def segments(seed: int) -> list[dict]:
        return [s.as_dict() for s in label_budget(ws, 0.2, seed=seed)[1]]

    assert segments(0) == segments(0)
    assert any(segments(k) != segments(0) for k in (1, 2, 3))


def test_a_budget_over_what_there_is_keeps_every_label(toy_data) -> None:
    ws = toy_data.target.splits["train"]
    cut, segments = label_budget(ws, 100.0, seed=0)
    torch.testing.assert_close(cut.y(), ws.y())
    assert [(s.recording, s.stop - s.start) for s in segments] == [
        (rid, 1500) for rid in ws.recording_ids
    ]


def test_bad_budgets_are_refused(toy_data) -> None:
    ws = toy_data.target.splits["train"]
    with pytest.raises(ValueError, match=r"microcat: .* ≥ 0 minutes, got -1"):
        label_budget(ws, -1.0, seed=0, name="microcat")
    with pytest.raises(ValueError, match=r"30 samples, shorter than one window \(50 samples"):
        label_budget(ws, 0.01, seed=0, name="microcat")
    with pytest.raises(ValueError, match="greater than or equal to 0"):
        ExperimentConfig(target_labels=TargetLabels(minutes=-2))


def test_the_flags_set_the_budget_and_the_rows() -> None:
    cfg = experiment_config(
        None,
        {"target_labels.minutes": 2.5, "target_labels.val_minutes": 1, "rows": "few-shot"},
    )
    assert cfg.target_labels == TargetLabels(minutes=2.5, val_minutes=1.0)
    assert cfg.rows == "few-shot"
    assert ExperimentConfig().target_labels == TargetLabels(minutes=None, val_minutes=None)


def _manual(data: TransferDataset, split: str, segments: list[dict]) -> TransferDataset:
    """``data`` with the target's ``split`` labels cut by hand to ``segments``."""
    ws = data.target.splits[split]
    keep = _inside(ws, segments)
    targets = torch.full_like(ws.targets, float("nan"))
    rows = ws.starts[keep] + ws.config.length - 1
    targets[rows] = ws.targets[rows]
    splits = {**data.target.splits, split: dataclasses.replace(ws, targets=targets)}
    return dataclasses.replace(data, target=dataclasses.replace(data.target, splits=splits))


def _row(res: Results, name: str) -> pd.DataFrame:
    return res.per_recording[res.per_recording["model"] == name].reset_index(drop=True)


@pytest.mark.slow
def test_supervised_rows_train_on_the_budget_alone(toy_data) -> None:
    """Target-only and joint under a budget score as when trained on a set cut by hand."""
    cfg = FAST.model_copy(update={"target_labels": TargetLabels(minutes=0.3, val_minutes=0.2)})
    rows = _rows(TARGET_ONLY, JOINT_SUPERVISED)
    res = run_experiment(cfg, data=toy_data, rows=rows)
    budget = res.dataset_summary["label_budget"]
    assert budget["train"]["labelled_minutes"] == pytest.approx(0.3)
    assert budget["val"]["labelled_minutes"] == pytest.approx(0.2)
    assert budget["train"]["available_minutes"] == pytest.approx(1.0)
    manual = _manual(toy_data, "train", budget["train"]["segments"])
    ref = run_experiment(FAST, data=manual, rows=rows)
    full = run_experiment(FAST, data=toy_data, rows=rows)
    for name in (TARGET_ONLY, JOINT_SUPERVISED):
        pd.testing.assert_frame_equal(_row(res, name), _row(ref, name))
        assert not _row(res, name).equals(_row(full, name))


def test_zero_minutes_skips_the_rows_that_need_target_labels(toy_data) -> None:
    cfg = FAST.model_copy(update={"target_labels": TargetLabels(minutes=0)})
    res = run_experiment(cfg, data=toy_data, rows=_rows(TARGET_ONLY, SOURCE_ONLY))
    assert list(res.table["model"]) == [SOURCE_ONLY]
    assert res.dataset_summary["skipped_rows"] == {
        TARGET_ONLY: "no labelled target training windows under the label budget"
    }
    assert res.dataset_summary["label_budget"]["train"]["segments"] == []
    with pytest.raises(ValueError, match="no row can be fitted under the label budget"):
        run_experiment(cfg, data=toy_data, rows=_rows(TARGET_ONLY))


@pytest.mark.slow
def test_the_autoencoder_sees_every_window_and_the_joint_head_the_budget(toy_data) -> None:
    """Under a budget the autoencoder is the full run's (it sees unlabelled windows too), and
    the joint head equals one fitted on a target set cut by hand."""
    cfg = FAST.model_copy(update={"target_labels": TargetLabels(minutes=0.4, val_minutes=0.3)})
    rows = [r for r in PAPER_ROWS if r.name == AE_JOINT_HEAD]
    res = run_experiment(cfg, data=toy_data, rows=rows)
    budget = res.dataset_summary["label_budget"]
    manual = _manual(
        _manual(toy_data, "train", budget["train"]["segments"]), "val", budget["val"]["segments"]
    )
    ref = run_experiment(FAST, data=manual, rows=rows)
    full = run_experiment(FAST, data=toy_data, rows=rows)
    pd.testing.assert_frame_equal(_row(res, AE_JOINT_HEAD), _row(ref, AE_JOINT_HEAD))
    np.testing.assert_array_equal(
        res.embeddings["latents_target"], full.embeddings["latents_target"]
    )
    assert not _row(res, AE_JOINT_HEAD).equals(_row(full, AE_JOINT_HEAD))


def test_fine_tunes_without_validation_labels_are_skipped(toy_data) -> None:
    cfg = FAST.model_copy(update={"target_labels": TargetLabels(minutes=0.3, val_minutes=0)})
    fine_tunes = [r for r in FEW_SHOT_ROWS if isinstance(r, FineTuneRow)]
    res = run_experiment(cfg, data=toy_data, rows=[*fine_tunes, *_rows(SOURCE_ONLY)])
    assert list(res.table["model"]) == [SOURCE_ONLY]
    assert res.dataset_summary["skipped_rows"] == {
        r.name: "no labelled target validation windows to stop the fine-tune on" for r in fine_tunes
    }
    assert res.dataset_summary["label_budget"]["val"]["labelled_windows"] == 0


def _budget(minutes: float | None, val_minutes: float | None = None) -> ExperimentConfig:
    labels = TargetLabels(minutes=minutes, val_minutes=val_minutes)
    return FAST.model_copy(update={"target_labels": labels})


def _samples(toy_recordings, split: str) -> int:
    """The toy target's samples in ``split``, counted from its recordings."""
    return sum(len(r.table) for r in toy_recordings[1] if r.meta.split == split)


def test_a_budget_over_the_labelled_training_minutes_is_refused(toy_data, toy_recordings) -> None:
    n = _samples(toy_recordings, "train")
    minutes = n / RATE / 60
    with pytest.raises(ValueError) as err:
        apply_label_budget(_budget(minutes + 0.5), toy_data)
    assert str(err.value) == (
        f"microcat: a training label budget of {minutes + 0.5:g} min (--target-minutes) is more "
        f"than the {minutes:g} min of labelled training recordings it has ({n} samples at 50 "
        f"Hz); give at most {minutes:g}, or leave --target-minutes out to keep every label"
    )
    cut, report = apply_label_budget(_budget(minutes), toy_data)
    torch.testing.assert_close(cut.target.splits["train"].y(), toy_data.target.splits["train"].y())
    assert report["train"]["labelled_minutes"] == pytest.approx(minutes)


def test_a_validation_budget_over_what_there_is_is_refused(toy_data, toy_recordings) -> None:
    n = _samples(toy_recordings, "val")
    minutes = n / RATE / 60
    with pytest.raises(ValueError) as err:
        apply_label_budget(_budget(0.3, minutes + 0.1), toy_data)
    assert str(err.value) == (
        f"microcat: a validation label budget of {minutes + 0.1:g} min (--target-val-minutes) "
        f"is more than the {minutes:g} min of labelled validation recordings it has ({n} "
        f"samples at 50 Hz); give at most {minutes:g}, or leave --target-val-minutes out to "
        "keep every label"
    )


def test_a_budget_on_a_target_without_labels_is_refused(toy_data) -> None:
    ws = toy_data.target.splits["train"]
    bare = dataclasses.replace(ws, targets=torch.full_like(ws.targets, float("nan")))
    splits = {**toy_data.target.splits, "train": bare}
    data = dataclasses.replace(toy_data, target=dataclasses.replace(toy_data.target, splits=splits))
    with pytest.raises(ValueError) as err:
        apply_label_budget(_budget(0.3), data)
    assert str(err.value) == (
        "microcat: a training label budget of 0.3 min (--target-minutes), but its training "
        "recordings (1 min) hold no labels; give --target-minutes 0, or add labelled "
        "recordings (vx, vy, wz, or camera poses)"
    )
    apply_label_budget(_budget(0), data)


def test_a_negative_budget_names_the_robot(toy_data) -> None:
    with pytest.raises(ValueError, match=r"^microcat: the validation label budget must be ≥ 0 "):
        check_budget(toy_data.target.splits["val"], -0.5, robot="microcat", split="val")


class _Events:
    def __init__(self) -> None:
        self.stages: list[str] = []

    def start(self, stage: str, total: int) -> None:
        self.stages.append(stage)

    def advance(self, stage: str, metrics: dict[str, float] | None = None) -> None:
        self.stages.append(stage)

    def end(self, stage: str) -> None:
        self.stages.append(stage)


def test_the_budget_is_refused_before_any_training(toy_data) -> None:
    events = _Events()
    with pytest.raises(ValueError, match="more than the 1 min of labelled training"):
        run_experiment(_budget(3.0), data=toy_data, rows=PAPER_ROWS, reporter=events)
    assert events.stages == []


def test_the_run_command_refuses_the_budget_in_one_line(data_dirs, tmp_path) -> None:
    args = ["run", *toy_cli_args(data_dirs, tmp_path / "r"), "--target-minutes", "2"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        "error: microcat: a training label budget of 2 min (--target-minutes) is more than the "
        "1 min of labelled training recordings it has (3000 samples at 50 Hz); give at most 1, "
        "or leave --target-minutes out to keep every label"
    )
    assert not (tmp_path / "r" / "results.json").exists()
