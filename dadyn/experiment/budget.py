"""The target's label budget: which of its training and validation windows keep their labels.

:func:`apply_label_budget` replaces the target's training and validation window sets by copies
whose labels outside the chosen segments are NaN (:func:`dadyn.data.windows.label_budget`);
every row sees only those labels, while the autoencoder and the aligner still see every
window's input.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from dadyn.data.dataset import TransferDataset
from dadyn.data.windows import LabelSegment, WindowSet, label_budget, sample_rate
from dadyn.experiment.config import ExperimentConfig

BUDGET_SPLITS: dict[str, tuple[str, int]] = {"train": ("minutes", 0), "val": ("val_minutes", 1)}
"""Split → (its ``target_labels`` key, the stream of the seed its segments are drawn from)."""


def _minutes(ws: WindowSet, samples: int) -> float:
    return round(samples / sample_rate(ws) / 60.0, 6)


def _report(ws: WindowSet, requested: float | None, segments: list[LabelSegment]) -> dict[str, Any]:
    labelled = sum(s.stop - s.start for s in segments)
    return {
        "requested_minutes": requested,
        "available_minutes": _minutes(ws, int(ws.samples.shape[0])),
        "labelled_minutes": _minutes(ws, labelled),
        "labelled_windows": len(ws.labelled()),
        "segments": [s.as_dict() for s in segments],
    }


def apply_label_budget(
    config: ExperimentConfig, data: TransferDataset
) -> tuple[TransferDataset, dict[str, Any]]:
    """``data`` with the target's labels cut to ``config.target_labels``, and the budget's
    report: per split the minutes asked for, available and labelled, and each labelled
    segment (recording, start and end time [s], samples, windows).

    Without a budget (``None``) ``data`` is returned as it is.
    """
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
