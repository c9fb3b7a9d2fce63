"""The rows of a run's table, each a spec: its name, what it trains on, how it predicts.

A row is fitted from the run's shared :class:`~dadyn.experiment.context.RowContext` and gives
back a :class:`FittedRow`, whose ``predict`` the run scores on every target test recording.
The paper's Table I is :data:`PAPER_ROWS`; a new row is one more spec in the list passed to
:func:`~dadyn.experiment.run.run_experiment` (``rows=``), and a new way of predicting is one
more :class:`RowSpec` subclass.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch

from dadyn.data.windows import WindowSet
from dadyn.experiment.context import Domain, RowContext
from dadyn.models.baseline import Regressor
from dadyn.registry import registry
from dadyn.train import History, encode, predict_regressor, train_regressor

TARGET_ONLY = "target-only"
JOINT_SUPERVISED = "joint supervised"
SOURCE_ONLY = "source-only"
AE_JOINT_HEAD = "AE joint head"
AE_SOURCE_HEAD = "AE source head"
ZERO_SHOT = AE_SOURCE_HEAD
"""The row that sees no target label: the paper's zero-shot transfer."""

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
    (``trains_on``, in that order)."""

    name: str
    trains_on: tuple[Domain, ...]

    def __post_init__(self) -> None:
        if not self.trains_on or any(d not in DOMAINS for d in self.trains_on):
            raise ValueError(
                f"row {self.name!r}: trains_on must name 'source' and/or 'target', "
                f"got {self.trains_on!r}"
            )

    @abstractmethod
    def fit(self, ctx: RowContext) -> FittedRow:
        """Train the row's predictor from the run's shared state."""


@dataclass(frozen=True)
class SupervisedRow(RowSpec):
    """A baseline: ``config.baseline_encoder`` and one linear layer, trained end to end on
    the labels of ``trains_on``'s training windows (standardised), under torch seed
    ``config.seed + seed_offset`` (so a row's numbers do not depend on the other rows)."""

    seed_offset: int = 1

    def fit(self, ctx: RowContext) -> FittedRow:
        cfg = ctx.config
        seed = cfg.seed + self.seed_offset
        torch.manual_seed(seed)
        model = Regressor(
            registry("encoders").create(
                cfg.baseline_encoder.name,
                cfg.baseline_encoder.params,
                n_features=ctx.data.n_features,
                window=cfg.window.length,
            )
        )
        sets = ctx.windows(self.trains_on, "train")
        history, scaler = train_regressor(
            model,
            sets,
            cfg.train,
            seed=seed,
            reporter=ctx.reporter,
            stage=self.name,
            label_scales=[ctx.divisor(ws) for ws in sets],
        )
        return FittedRow(
            predict=lambda ws: predict_regressor(model, scaler, ws),
            history=history,
            weights=model.state_dict(),
        )


def _stack(parts: list[tuple[np.ndarray, np.ndarray]], k: int) -> np.ndarray:
    return np.concatenate([part[k] for part in parts])


@dataclass(frozen=True)
class ProbeRow(RowSpec):
    """A ``config.probe`` read-out of the trained autoencoder's frozen latents, fitted on the
    labels of ``trains_on``'s training windows and tuned on their validation windows."""

    def fit(self, ctx: RowContext) -> FittedRow:
        train = [ctx.latents(d, "train") for d in self.trains_on]
        val = [ctx.latents(d, "val") for d in self.trains_on]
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
