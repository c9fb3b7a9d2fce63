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
import re
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import ClassVar, Literal

import numpy as np
import torch

from dadyn.data.dataset import TransferDataset
from dadyn.data.windows import WindowSet
from dadyn.errors import ExportError
from dadyn.experiment.config import ExperimentConfig
from dadyn.experiment.context import Domain, RowContext
from dadyn.experiment.row_graph import (
    RowGraph,
    Weights,
    label_scaler,
    load_weights,
    network_graph,
    probe_graph,
)
from dadyn.models.adapter import ResidualAdapter
from dadyn.models.baseline import Regressor
from dadyn.models.ensemble import DeepVlEncoder, EnsembleRegressor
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
ADAPTED = "source-only, residual adapter"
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
    predict_std
        Windows → (W × 3) predictive standard deviations in the heads' units, for a row that
        gives a variance (None: it gives none).
    size
        A network row's ``parameters`` and per-update latency ``update_ms``
        (:func:`size_stats`), for the run's manifest (kept out of ``stats``: a latency is
        this machine's, not the fit's).
    """

    predict: Callable[[WindowSet], np.ndarray]
    history: History | None = None
    weights: dict[str, torch.Tensor] | None = None
    stats: dict[str, float] = field(default_factory=dict)
    predict_std: Callable[[WindowSet], np.ndarray] | None = None
    size: dict[str, float] = field(default_factory=dict)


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
    has_graph: ClassVar[bool] = False
    """Whether :meth:`graph` gives the row's on-board form (what ``dadyn export`` writes)."""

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

    def graph(self, ctx: RowContext, weights: Weights, stats: Mapping[str, float]) -> RowGraph:
        """The fitted row as one module from standardised target windows to SI velocity,
        rebuilt from the run's saved ``weights`` and the row's diagnostics ``stats``
        (``results.json``); a row whose :attr:`has_graph` is true must give it."""
        raise ExportError(f"row {self.name!r} ({type(self).__name__}) has no on-board graph form")

    def missing(self, ctx: RowContext) -> str | None:
        """Why the row cannot be fitted under the run's label budget (None: it can): one of
        ``trains_on`` has no labelled training window."""
        empty = [d for d in self.trains_on if ctx.labelled(d, "train") == 0]
        if empty:
            return f"no labelled {' or '.join(empty)} training windows under the label budget"
        return None


GAIN_FEATURES = re.compile(r"fin\d+_amp|fin_freq|fin\d+_freq")
"""The actuation magnitudes the ensemble's gain augmentation scales (an offset's sin and cos
are a direction, not a gain)."""


def build_regressor(
    config: ExperimentConfig, data: TransferDataset
) -> Regressor | EnsembleRegressor:
    """The untrained baseline of ``config.baseline_encoder``: one linear layer on the encoder,
    or, for the ``deepvl`` ensemble, its per-member Gaussian heads (with the robots'
    actuation columns for the gain augmentation)."""
    encoder = registry("encoders").create(
        config.baseline_encoder.name,
        config.baseline_encoder.params,
        n_features=data.n_features,
        window=config.window.length,
    )
    if not isinstance(encoder, DeepVlEncoder):
        return Regressor(encoder)
    names = data.source.feature_names
    cols = [j for j, f in enumerate(names) if GAIN_FEATURES.fullmatch(f)]
    shift = [dom.scaling.offset[cols] / dom.scaling.scale[cols] for dom in data.domains]
    return EnsembleRegressor(
        encoder,
        gain_columns=torch.tensor(cols, dtype=torch.long),
        gain_shift=torch.from_numpy(np.stack(shift)).float(),
    )


def _regressor(ctx: RowContext) -> Regressor | EnsembleRegressor:
    return build_regressor(ctx.config, ctx.data)


UPDATE_REPEATS = 20
"""Single-window forward passes timed for a network row's per-update latency."""


@torch.no_grad()
def size_stats(model: torch.nn.Module, windows: WindowSet) -> dict[str, float]:
    """A network's parameter count and its median per-update latency (one window, eval mode,
    on this machine's threads) in ms: what the run's manifest reports."""
    model.eval()
    x = windows.x(torch.arange(min(1, len(windows))))
    times = []
    for _ in range(UPDATE_REPEATS):
        t0 = time.perf_counter()
        model(x)
        times.append(time.perf_counter() - t0)
    return {
        "parameters": float(sum(p.numel() for p in model.parameters())),
        "update_ms": float(np.median(times) * 1e3),
    }


@torch.no_grad()
def predict_std(
    model: torch.nn.Module, scaler: LabelScaler, windows: WindowSet, batch: int = 4096
) -> np.ndarray:
    """The predictive standard deviation (W × 3) of an ensemble baseline, in the heads' label
    units (its variance de-standardised by the label scaler)."""
    model.eval()
    out = [
        model.variance(windows.x(torch.arange(i, min(i + batch, len(windows))))).sqrt() * scaler.std
        for i in range(0, len(windows), batch)
    ]
    return torch.cat(out).numpy()


def _network_row(
    model: torch.nn.Module,
    scaler: LabelScaler,
    history: History,
    ctx: RowContext,
    stats: dict[str, float] | None = None,
) -> FittedRow:
    """A trained baseline as a fitted row: its predictions, and its variance where it gives
    one; its size and latency in ``size``."""

    def std(ws: WindowSet) -> np.ndarray:
        return predict_std(model, scaler, ws)

    return FittedRow(
        predict=lambda ws: predict_regressor(model, scaler, ws),
        history=history,
        weights=model.state_dict(),
        stats=stats or {},
        predict_std=std if getattr(model, "gives_variance", False) else None,
        size=size_stats(model, ctx.data.target.splits["test"]),
    )


def _set_weights(
    ctx: RowContext, trains_on: tuple[Domain, ...], weights: tuple[float, ...]
) -> list[float]:
    """One loss weight per training set of :meth:`RowContext.windows`: each role's weight
    for each of its robots (every source robot weighs as the source)."""
    return [w for d, w in zip(trains_on, weights, strict=True) for _ in ctx.robots(d)]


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
        tune = (
            None if weights is None else FineTune(set_weights=_set_weights(ctx, trains_on, weights))
        )
        history, scaler = train_regressor(
            model,
            sets,
            ctx.config.train,
            seed=seed,
            reporter=ctx.reporter,
            stage=stage,
            label_scales=[ctx.divisor(ws) for ws in sets],
            tune=tune,
            checkpoint=ctx.checkpoint(checkpoint or stage),
        )
        ctx.cache[key] = (model, history, scaler)
    return ctx.cache[key]  # type: ignore[return-value]


def _regressor_graph(
    ctx: RowContext,
    row: str,
    weights: Weights,
    stats: Mapping[str, float],
    scaled_on: tuple[Domain, ...],
    adapter_hidden: int | None = None,
) -> RowGraph:
    """A network row's graph form: the baseline the config builds (in a residual adapter of
    ``adapter_hidden`` units, for an adapter row) with the row's saved weights, and the label
    scaler fitted on ``scaled_on``'s windows, as its training fitted it."""
    net: Regressor | EnsembleRegressor | ResidualAdapter = _regressor(ctx)
    if adapter_hidden is not None:
        net = ResidualAdapter(net, ctx.data.n_features, hidden=adapter_hidden)
    load_weights(net, weights, row, row)
    scaler = label_scaler(ctx, scaled_on)
    return network_graph(net, scaler, ctx, stats, gives_variance=net.gives_variance)


@dataclass(frozen=True)
class SupervisedRow(RowSpec):
    """A baseline: ``config.baseline_encoder`` and one linear layer, trained end to end on
    the labels of ``trains_on``'s training windows (standardised), under torch seed
    ``config.seed + seed_offset`` (so a row's numbers do not depend on the other rows).

    ``weights`` (one per ``trains_on`` role; every source robot takes the source's) weighs
    each robot's windows in the loss, e.g. ``(1.0, 10.0)`` counts each target window as ten
    source windows.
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
        return _network_row(model, scaler, history, ctx)

    has_graph: ClassVar[bool] = True

    def graph(self, ctx: RowContext, weights: Weights, stats: Mapping[str, float]) -> RowGraph:
        return _regressor_graph(ctx, self.name, weights, stats, self.trains_on)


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
        return _network_row(model, scaler, history, ctx, {"epoch": float(best)})

    has_graph: ClassVar[bool] = True

    def graph(self, ctx: RowContext, weights: Weights, stats: Mapping[str, float]) -> RowGraph:
        return _regressor_graph(ctx, self.name, weights, stats, self.pretrain_on)


@dataclass(frozen=True)
class AdapterRow(RowSpec):
    """A baseline pre-trained on ``pretrain_on``'s labels (by default the very network of the
    ``source-only`` row), frozen, with a residual adapter
    (:class:`~dadyn.models.adapter.ResidualAdapter`: an input affine map and a ``hidden``-wide
    residual MLP) trained on ``trains_on``'s labelled target windows, keeping the epoch with
    the lowest MSE on their labelled validation windows (``patience`` as in
    :class:`FineTuneRow`). ``trains_on`` must name the target: the adapter is what a few
    target labels teach."""

    pretrain_on: tuple[Domain, ...] = ("source",)
    seed_offset: int = 3
    hidden: int = 16
    patience: int = 10
    epochs: int | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if "target" not in self.trains_on:
            raise ValueError(
                f"row {self.name!r}: an adapter learns from target labels: trains_on must "
                f"include 'target', got {self.trains_on!r}"
            )
        if self.hidden <= 0:
            raise ValueError(f"row {self.name!r}: hidden must be positive, got {self.hidden}")

    def missing(self, ctx: RowContext) -> str | None:
        empty = [d for d in self.trains_on if ctx.labelled(d, "val") == 0]
        if empty:
            return f"no labelled {' or '.join(empty)} validation windows to stop the adapter on"
        return super().missing(ctx)

    def fit(self, ctx: RowContext) -> FittedRow:
        base, _, scaler = _trained(
            ctx, self.pretrain_on, self.seed_offset, None, self.name, f"{self.name}: pre-training"
        )
        torch.manual_seed(ctx.config.seed + self.seed_offset)
        model = ResidualAdapter(copy.deepcopy(base), ctx.data.n_features, hidden=self.hidden)
        sets = ctx.windows(self.trains_on, "train")
        val = ctx.windows(self.trains_on, "val")
        train_cfg = ctx.config.train
        if self.epochs is not None:
            train_cfg = train_cfg.model_copy(update={"epochs": self.epochs})
        history, _ = train_regressor(
            model,
            sets,
            train_cfg,
            seed=ctx.config.seed + self.seed_offset,
            reporter=ctx.reporter,
            stage=self.name,
            label_scales=[ctx.divisor(ws) for ws in sets],
            tune=FineTune(
                params=model.adapted_parameters(),
                scaler=scaler,
                early_stopping=EarlyStopping(
                    val, self.patience, label_scales=[ctx.divisor(ws) for ws in val]
                ),
            ),
            checkpoint=ctx.checkpoint(self.name),
        )
        best = int(np.argmin(history.losses["val_mse"])) + 1
        return _network_row(model, scaler, history, ctx, {"epoch": float(best)})

    has_graph: ClassVar[bool] = True

    def graph(self, ctx: RowContext, weights: Weights, stats: Mapping[str, float]) -> RowGraph:
        return _regressor_graph(ctx, self.name, weights, stats, self.pretrain_on, self.hidden)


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

    has_graph: ClassVar[bool] = True

    def graph(self, ctx: RowContext, weights: Weights, stats: Mapping[str, float]) -> RowGraph:
        return probe_graph(self.name, self.trains_on, ctx, weights)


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
    AdapterRow(ADAPTED, ("target",)),
)
"""Rows for a few labelled target minutes (``--target-minutes``), beyond the paper's."""
