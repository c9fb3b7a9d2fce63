"""The rows of a run's table, each a spec: its name, what it trains on, how it predicts.

A row is fitted from the run's shared :class:`~dadyn.experiment.context.RowContext` and gives
back a :class:`FittedRow`, whose ``predict`` the run scores on every target test recording.
The paper's Table I is :data:`PAPER_ROWS`; a new row is one more spec in a row set
(:mod:`dadyn.experiment.row_set`, the ``dadyn.rows`` plugin group) or in the list passed to
:func:`~dadyn.experiment.run.run_experiment` (``rows=``), and a new way of predicting is one
more :class:`RowSpec` subclass.
"""

from __future__ import annotations

import copy
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ClassVar, Literal

import numpy as np
import torch

from dadyn.data.windows import WindowSet
from dadyn.experiment.context import Domain, RowContext
from dadyn.models.baseline import Regressor
from dadyn.registry import registry
from dadyn.train import (
    EarlyStopping,
    FineTune,
    History,
    LabelScaler,
    encode,
    predict_regressor,
    train_regressor,
)

TARGET_ONLY = "target-only"
JOINT_SUPERVISED = "joint supervised"
SOURCE_ONLY = "source-only"
AE_JOINT_HEAD = "AE joint head"
AE_SOURCE_HEAD = "AE source head"
ZERO_SHOT = AE_SOURCE_HEAD
"""The row that sees no target label: the paper's zero-shot transfer."""
HEAD_FINE_TUNED = "source-only, head fine-tuned"
FINE_TUNED = "source-only, fine-tuned"
AE_TARGET_HEAD = "AE target head"
JOINT_UP_WEIGHTED = "joint supervised, target ×10"

DOMAINS: tuple[Domain, ...] = ("source", "target")


@dataclass
class FittedRow:
    """A row after fitting.

    Attributes
    ----------
    predict
        Windows → (W × 3) predictions in the heads' label units (SI unless
        ``label_scale='fin-tip'``; the run multiplies them by the target's scale).
    history
        Per-epoch losses, when the row trained a network.
    weights
        Its trained tensors, saved in ``weights.pt`` under the row's name.
    stats
        Diagnostics of the fit (e.g. the linear probe's ``alpha``).
    """

    predict: Callable[[WindowSet], np.ndarray]
    history: History | None = None
    weights: dict[str, torch.Tensor] | None = None
    stats: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class RowSpec(ABC):
    """One row of the table: ``name`` and the robots whose labelled windows it fits on
    (``trains_on``, in that order; empty for a row that learns nothing, such as the gyro).

    ``predicts`` names the components the row estimates (the others it leaves NaN); a row
    whose ``learns`` is true needs at least one robot in ``trains_on``.
    """

    name: str
    trains_on: tuple[Domain, ...]
    predicts: ClassVar[tuple[str, ...]] = ("vx", "vy", "wz")
    learns: ClassVar[bool] = True

    def __post_init__(self) -> None:
        known = all(d in DOMAINS for d in self.trains_on)
        if (
            not known
            or len(set(self.trains_on)) != len(self.trains_on)
            or (self.learns and not self.trains_on)
        ):
            raise ValueError(
                f"row {self.name!r}: trains_on must name 'source' and/or 'target' (each once), "
                f"got {self.trains_on!r}"
            )

    @abstractmethod
    def fit(self, ctx: RowContext) -> FittedRow:
        """Train the row's predictor from the run's shared state."""

    def missing(self, ctx: RowContext) -> str | None:
        """Why the row cannot be fitted under the run's label budget (None: it can): one of
        ``trains_on`` has no labelled training window."""
        empty = [d for d in self.trains_on if ctx.labelled(d, "train") == 0]
        if empty:
            return f"no labelled {' or '.join(empty)} training windows under the label budget"
        return None


def _regressor(ctx: RowContext) -> Regressor:
    cfg = ctx.config
    return Regressor(
        registry("encoders").create(
            cfg.baseline_encoder.name,
            cfg.baseline_encoder.params,
            n_features=ctx.data.n_features,
            window=cfg.window.length,
        )
    )


def _trained(
    ctx: RowContext,
    trains_on: tuple[Domain, ...],
    seed_offset: int,
    weights: tuple[float, ...] | None,
    stage: str,
    checkpoint: str | None = None,
) -> tuple[Regressor, History, LabelScaler]:
    """A baseline trained on ``trains_on``'s labels under torch seed ``seed + seed_offset``,
    trained once per run and key (so a fine-tune starts from the very network of its row);
    its checkpoint is ``checkpoint`` (default ``stage``)."""
    key = ("regressor", trains_on, seed_offset, weights)
    if key not in ctx.cache:
        seed = ctx.config.seed + seed_offset
        torch.manual_seed(seed)
        model = _regressor(ctx)
        sets = ctx.windows(trains_on, "train")
        history, scaler = train_regressor(
            model,
            sets,
            ctx.config.train,
            seed=seed,
            reporter=ctx.reporter,
            stage=stage,
            label_scales=[ctx.divisor(ws) for ws in sets],
            tune=None if weights is None else FineTune(set_weights=list(weights)),
            checkpoint=ctx.checkpoint(checkpoint or stage),
        )
        ctx.cache[key] = (model, history, scaler)
    return ctx.cache[key]  # type: ignore[return-value]


@dataclass(frozen=True)
class SupervisedRow(RowSpec):
    """A baseline: ``config.baseline_encoder`` and one linear layer, trained end to end on
    the labels of ``trains_on``'s training windows (standardised), under torch seed
    ``config.seed + seed_offset`` (so a row's numbers do not depend on the other rows).

    ``weights`` (one per ``trains_on`` robot) weighs each robot's windows in the loss, e.g.
    ``(1.0, 10.0)`` counts each target window as ten source windows.
    """

    seed_offset: int = 1
    weights: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.weights is not None and (
            len(self.weights) != len(self.trains_on) or min(self.weights) <= 0
        ):
            raise ValueError(
                f"row {self.name!r}: weights must be one positive number per trains_on robot "
                f"({len(self.trains_on)}), got {self.weights!r}"
            )

    def fit(self, ctx: RowContext) -> FittedRow:
        model, history, scaler = _trained(
            ctx, self.trains_on, self.seed_offset, self.weights, self.name
        )
        return FittedRow(
            predict=lambda ws: predict_regressor(model, scaler, ws),
            history=history,
            weights=model.state_dict(),
        )


@dataclass(frozen=True)
class FineTuneRow(RowSpec):
    """A baseline pre-trained on ``pretrain_on``'s labels (as :class:`SupervisedRow` with
    ``seed_offset``: by default the very network of the ``source-only`` row), then fine-tuned
    on ``trains_on``'s labelled training windows: its output layer only (``part="head"``) or
    the whole network (``"all"``), with the pre-trained label scaler, for at most ``epochs``
    (default ``config.train.epochs``), keeping the epoch with the lowest MSE on
    ``trains_on``'s labelled validation windows and stopping ``patience`` epochs after it.
    ``lr_scale`` multiplies ``config.train.lr`` for the fine-tune: a whole network fitted to a
    minute of labels at the pre-training rate overfits within its first epoch."""

    pretrain_on: tuple[Domain, ...] = ("source",)
    part: Literal["head", "all"] = "all"
    seed_offset: int = 3
    patience: int = 10
    epochs: int | None = None
    lr_scale: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (self.lr_scale > 0 and math.isfinite(self.lr_scale)):
            raise ValueError(
                f"row {self.name!r}: lr_scale must be a positive number, got {self.lr_scale!r}"
            )

    def missing(self, ctx: RowContext) -> str | None:
        empty = [d for d in self.trains_on if ctx.labelled(d, "val") == 0]
        if empty:
            return f"no labelled {' or '.join(empty)} validation windows to stop the fine-tune on"
        return super().missing(ctx)

    def fit(self, ctx: RowContext) -> FittedRow:
        base, _, scaler = _trained(
            ctx, self.pretrain_on, self.seed_offset, None, self.name, f"{self.name}: pre-training"
        )
        model = copy.deepcopy(base)
        sets = ctx.windows(self.trains_on, "train")
        val = ctx.windows(self.trains_on, "val")
        update: dict[str, float] = {"lr": ctx.config.train.lr * self.lr_scale}
        if self.epochs is not None:
            update["epochs"] = self.epochs
        train_cfg = ctx.config.train.model_copy(update=update)
        history, _ = train_regressor(
            model,
            sets,
            train_cfg,
            seed=ctx.config.seed + self.seed_offset,
            reporter=ctx.reporter,
            stage=self.name,
            label_scales=[ctx.divisor(ws) for ws in sets],
            tune=FineTune(
                params=list((model.out if self.part == "head" else model).parameters()),
                scaler=scaler,
                early_stopping=EarlyStopping(
                    val, self.patience, label_scales=[ctx.divisor(ws) for ws in val]
                ),
            ),
            checkpoint=ctx.checkpoint(self.name),
        )
        best = int(np.argmin(history.losses["val_mse"])) + 1
        return FittedRow(
            predict=lambda ws: predict_regressor(model, scaler, ws),
            history=history,
            weights=model.state_dict(),
            stats={"epoch": float(best)},
        )


def _stack(parts: list[tuple[np.ndarray, np.ndarray]], k: int) -> np.ndarray:
    return np.concatenate([part[k] for part in parts])


@dataclass(frozen=True)
class ProbeRow(RowSpec):
    """A ``config.probe`` read-out of the trained autoencoder's frozen latents, fitted on the
    labels of ``trains_on``'s training windows and tuned on their validation windows."""

    def missing(self, ctx: RowContext) -> str | None:
        if all(ctx.labelled(d, "val") == 0 for d in self.trains_on):
            return "no labelled validation windows to tune the probe on"
        return super().missing(ctx)

    def fit(self, ctx: RowContext) -> FittedRow:
        train = [ctx.latents(d, "train") for d in self.trains_on]
        val = [ctx.latents(d, "val") for d in self.trains_on if ctx.labelled(d, "val")]
        probe = registry("probes").create(ctx.config.probe.name, ctx.config.probe.params)
        probe = probe.fit(_stack(train, 0), _stack(train, 1), _stack(val, 0), _stack(val, 1))
        encoder = ctx.autoencoder().model.encoder
        return FittedRow(
            predict=lambda ws: probe.predict(encode(encoder, ws)),
            stats={k: float(v) for k, v in probe.stats.items()},
        )


PAPER_ROWS: tuple[RowSpec, ...] = (
    SupervisedRow(TARGET_ONLY, ("target",), seed_offset=1),
    SupervisedRow(JOINT_SUPERVISED, ("source", "target"), seed_offset=2),
    SupervisedRow(SOURCE_ONLY, ("source",), seed_offset=3),
    ProbeRow(AE_JOINT_HEAD, ("source", "target")),
    ProbeRow(AE_SOURCE_HEAD, ("source",)),
)
"""The rows of the paper's Table I, in its order."""

MODELS: tuple[str, ...] = tuple(r.name for r in PAPER_ROWS)
"""The names of the paper's rows, in its order."""

FEW_SHOT_ROWS: tuple[RowSpec, ...] = (
    FineTuneRow(HEAD_FINE_TUNED, ("target",), part="head"),
    FineTuneRow(FINE_TUNED, ("target",), part="all", lr_scale=0.1),
    ProbeRow(AE_TARGET_HEAD, ("target",)),
    SupervisedRow(JOINT_UP_WEIGHTED, ("source", "target"), seed_offset=2, weights=(1.0, 10.0)),
)
"""Rows for a few labelled target minutes (``--target-minutes``), beyond the paper's."""
