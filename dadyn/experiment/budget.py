"""The target's label budget: which of its training and validation windows keep their labels.

:func:`apply_label_budget` replaces the target's training and validation window sets by copies
whose labels outside the chosen segments are NaN (:func:`dadyn.data.windows.label_budget`);
every row sees only those labels, while the autoencoder and the aligner still see every
window's input.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import torch

from dadyn.data.dataset import TransferDataset
from dadyn.data.windows import LabelSegment, WindowSet, label_budget, sample_rate
from dadyn.errors import DadynError
from dadyn.experiment.config import ExperimentConfig

BUDGET_SPLITS: dict[str, tuple[str, int]] = {"train": ("minutes", 0), "val": ("val_minutes", 1)}
"""Split → (its ``target_labels`` key, the stream of the seed its segments are drawn from)."""

BUDGET_FLAGS: dict[str, str] = {"train": "--target-minutes", "val": "--target-val-minutes"}
"""Split → the ``dadyn run`` flag that sets its budget."""

_SPLIT_WORDS: dict[str, str] = {"train": "training", "val": "validation"}


def _minutes(ws: WindowSet, samples: int) -> float:
    return round(samples / sample_rate(ws) / 60.0, 6)


def check_budget(ws: WindowSet, minutes: float | None, *, robot: str, split: str) -> None:
    """Refuse a budget that ``ws`` cannot meet, naming the robot and the minutes it has.

    The minutes available are those of the split's recordings, counted in samples as
    :func:`dadyn.data.windows.label_budget` counts them (camera dropouts inside a recording
    count, as they do in a budget's segments).

    Raises
    ------
    ValueError
        A negative budget; a positive one on a split without a single label; one of more
        samples than the split's recordings hold.
    """
    if minutes is None:
        return
    words, flag = _SPLIT_WORDS[split], BUDGET_FLAGS[split]
    if not math.isfinite(minutes):
        raise DadynError(
            f"{robot}: the {words} label budget ({flag}) must be a finite number of minutes, "
            f"got {minutes:g}"
        )
    if minutes < 0:
        raise DadynError(f"{robot}: the {words} label budget must be ≥ 0 minutes, got {minutes:g}")
    rate = sample_rate(ws)
    total = int(ws.samples.shape[0])
    at_most = math.floor(round(total / rate / 60.0 * 100, 6)) / 100
    if minutes > 0 and not bool(torch.isfinite(ws.targets).all(dim=1).any()):
        raise DadynError(
            f"{robot}: a {words} label budget of {minutes:g} min ({flag}), but its {words} "
            f"recordings ({at_most:g} min) hold no labels; give {flag} 0, or add labelled "
            "recordings (vx, vy, wz, or camera poses)"
        )
    if minutes * 60 * rate > total + 1 or math.floor(minutes * 60 * rate + 1e-6) > total:
        raise DadynError(
            f"{robot}: a {words} label budget of {minutes:g} min ({flag}) is more than the "
            f"{total / rate / 60.0:.4g} min of labelled {words} recordings it has ({total} "
            f"samples at {rate:g} Hz); give at most {at_most:g}, or leave {flag} out to keep "
            "every label"
        )


def _report(ws: WindowSet, requested: float | None, segments: list[LabelSegment]) -> dict[str, Any]:
    labelled = sum(s.stop - s.start for s in segments)
    return {
        "requested_minutes": requested,
        "available_minutes": _minutes(ws, int(ws.samples.shape[0])),
        "labelled_minutes": _minutes(ws, labelled),
        "labelled_windows": len(ws.labelled()),
        "segments": [s.as_dict() for s in segments],
    }


def check_budgets(config: ExperimentConfig, data: TransferDataset) -> None:
    """Refuse ``config.target_labels`` where the target's training or validation split cannot
    meet it (:func:`check_budget`): what a run checks before it cuts any label, and a curve
    before any of its cells trains."""
    for split, (key, _) in BUDGET_SPLITS.items():
        check_budget(
            data.target.splits[split],
            getattr(config.target_labels, key),
            robot=data.target.robot,
            split=split,
        )


def apply_label_budget(
    config: ExperimentConfig, data: TransferDataset
) -> tuple[TransferDataset, dict[str, Any]]:
    """``data`` with the target's labels cut to ``config.target_labels``, and the budget's
    report: per split the minutes asked for, available and labelled, and each labelled
    segment (recording, start and end time [s], samples, windows).

    Without a budget (``None``) ``data`` is returned as it is.

    Raises
    ------
    ValueError
        A budget the target cannot meet (:func:`check_budget`), for either split, before any
        labels are cut.
    """
    check_budgets(config, data)
    target = data.target
    splits = dict(target.splits)
    report: dict[str, Any] = {}
    for split, (key, stream) in BUDGET_SPLITS.items():
        minutes = getattr(config.target_labels, key)
        ws, segments = label_budget(
            splits[split], minutes, seed=(config.seed, stream), name=f"{target.robot} {split}"
        )
        if minutes is not None:
            splits[split] = ws
        report[split] = _report(splits[split], minutes, segments)
    if all(getattr(config.target_labels, key) is None for key, _ in BUDGET_SPLITS.values()):
        return data, report
    budgeted = dataclasses.replace(data, target=dataclasses.replace(target, splits=splits))
    return budgeted, report
