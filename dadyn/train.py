"""Training loops: the autoencoder with alignment, and the supervised baselines.

Batches are gathered straight from the robots' window indices (no per-sample Dataset/collate;
``x_t`` and ``x_{t+1}`` in one gather, see :mod:`dadyn.data.batches`) and Adam runs as one
fused kernel, which is what makes the loop several times faster than a plain DataLoader loop
over the same model (``benchmarks/test_method_speed.py``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from dadyn.checkpoint import Resumed, StageCheckpoint
from dadyn.data.batches import PairedBatches
from dadyn.data.windows import WindowSet
from dadyn.errors import DadynError
from dadyn.models.aligner import Aligner
from dadyn.models.autoencoder import Autoencoder
from dadyn.progress import NullReporter, Reporter
from dadyn.train_config import TrainConfig


class TrainingDivergedError(DadynError, RuntimeError):
    """A loss term became NaN or infinite (a learning rate or loss weight too large for the
    data, most often): a failed run, reported in one line."""


@dataclass
class History:
    """Per-epoch means of each loss term, and the aligner's diagnostics."""

    losses: dict[str, list[float]] = field(default_factory=dict)

    def add(self, epoch_sums: dict[str, float], steps: int) -> None:
        for k, v in epoch_sums.items():
            self.losses.setdefault(k, []).append(v / steps)

    def last(self) -> dict[str, float]:
        return {k: v[-1] for k, v in self.losses.items() if v}


def _check(name: str, value: torch.Tensor, stage: str, epoch: int, step: int) -> None:
    if not torch.isfinite(value):
        raise TrainingDivergedError(
            f"{stage}: loss term {name} is {value.item()} at epoch {epoch + 1}, step {step + 1}; "
            "lower the learning rate or check the input scaling"
        )


def make_adam(groups: list[dict], lr: float) -> torch.optim.Adam:
    """Adam with the paper's settings, as the fused kernel where every parameter allows it
    (one kernel for all tensors instead of a dozen small ops per tensor)."""
    groups = [{**g, "params": list(g["params"])} for g in groups]
    fused = all(
        p.is_floating_point() and p.device.type in ("cpu", "cuda")
        for g in groups
        for p in g["params"]
    )
    return torch.optim.Adam(groups, lr=lr, fused=fused)


def _resume(
    checkpoint: StageCheckpoint | None,
    modules: dict[str, nn.Module],
    opt: torch.optim.Optimizer,
    gen: torch.Generator,
    history: History,
    epochs: int,
) -> Resumed | None:
    """Restore a stage of ``epochs`` epochs from its checkpoint (its history into
    ``history``); None: none."""
    if checkpoint is None:
        return None
    saved = checkpoint.begin(modules, opt, gen, epochs=epochs)
    if saved is not None:
        history.losses = saved.history
    return saved


def _start(
    reporter: Reporter, stage: str, epochs: int, history: History, saved: Resumed | None
) -> int:
    """Start the stage's progress, replaying the epochs a checkpoint restored (so that the
    reporter sees what an uninterrupted run shows); the first epoch left to train."""
    reporter.start(stage, epochs)
    done = 0 if saved is None else saved.epoch
    for k in range(done):
        reporter.advance(stage, {name: v[k] for name, v in history.losses.items() if len(v) > k})
    if saved is not None and (saved.finished or saved.extra.get("stop")):
        return epochs
    return done


def _per_set(pooled: torch.Tensor, bounds: torch.Tensor) -> list[torch.Tensor]:
    """Indices into window sets laid end to end (``bounds``: where each set ends) as each
    set's own indices, in the order drawn."""
    if len(bounds) == 1:
        return [pooled]
    owner = torch.bucketize(pooled, bounds[:-1], right=True)
    starts = torch.cat([bounds.new_zeros(1), bounds[:-1]])
    return [pooled[owner == k] - starts[k] for k in range(len(bounds))]


def _cycled_permutation(n: int, total: int, gen: torch.Generator) -> torch.Tensor:
    reps = math.ceil(total / n)
    return torch.cat([torch.randperm(n, generator=gen) for _ in range(reps)])[:total]


@dataclass(frozen=True)
class LossTerms:
    """The autoencoder's loss terms on one batch, and their weighted sum."""

    recon: torch.Tensor
    dyn: torch.Tensor
    align: torch.Tensor
    total: torch.Tensor


def autoencoder_losses(
    model: Autoencoder,
    aligner: Aligner,
    x: torch.Tensor,
    x_next: torch.Tensor,
    a: torch.Tensor,
    n_source: int | Sequence[int],
    config: TrainConfig,
    progress: float = 0.0,
) -> LossTerms:
    """``L_recon``, ``L_dyn``, ``L_align`` and ``L_recon + λ_dyn·L_dyn + λ_align·L_align``.

    The first rows of the batch (``x``, ``x_next``, ``a``) are the source robots', the rest
    the target's: ``n_source`` counts them, one number for one source robot, or one per source
    robot in batch order. Source robot k is decoded by decoder 0 (k = 0) or k + 1, the target
    by decoder 1 (the domains of :class:`~dadyn.data.dataset.TransferDataset`). ``L_recon``
    is the mean over the batch's robots of each robot's reconstruction MSE through its own
    decoder; ``L_dyn`` compares the dynamics head's ẑ_{t+1} with the encoded ``x_next``
    (without gradient when ``config.detach_dyn_target``); ``L_align`` is the aligner's
    divergence between the pooled sources' latents and the target's, and ``progress``
    ∈ [0, 1] goes to it.
    """
    z = model.encoder(x)
    counts = [n_source] if isinstance(n_source, int) else list(n_source)
    n = sum(counts)
    counts.append(len(x) - n)
    decoders = [0, *range(2, len(counts)), 1]
    ends = np.cumsum(counts).tolist()
    recon = torch.stack(
        [
            F.mse_loss(model.decoders[k](z[end - c : end]), x[end - c : end])
            for k, c, end in zip(decoders, counts, ends, strict=True)
            if c > 0
        ]
    ).mean()
    if config.detach_dyn_target:
        with torch.no_grad():
            z_next = model.encoder(x_next)
    else:
        z_next = model.encoder(x_next)
    dyn = F.mse_loss(model.dynamics(z, a), z_next)
    align = aligner(z[:n], z[n:], progress=progress)
    total = recon + config.lambda_dyn * dyn + config.lambda_align * align
    return LossTerms(recon=recon, dyn=dyn, align=align, total=total)


def train_autoencoder(
    model: Autoencoder,
    aligner: Aligner,
    source: WindowSet | Sequence[WindowSet],
    target: WindowSet,
    config: TrainConfig,
    *,
    seed: int,
    reporter: Reporter | None = None,
    stage: str = "autoencoder",
    checkpoint: StageCheckpoint | None = None,
) -> History:
    """Minimise ``L_recon + λ_dyn·L_dyn + λ_align·L_align`` over the robots' windows.

    ``source`` is one source robot's windows, or one set per source robot (in the order of
    their decoders, :func:`autoencoder_losses`), whose windows are pooled. Every batch holds
    half source and half target windows; an epoch is one pass over the larger side's windows
    (the smaller one is cycled). The loss terms are those of :func:`autoencoder_losses`. With
    a ``checkpoint`` the stage is saved after every epoch and resumes from it (a finished
    stage is loaded, not trained).
    """
    reporter = reporter or NullReporter()
    gen = torch.Generator().manual_seed(seed)
    groups = [{"params": model.parameters()}]
    aligner_params = [p for p in aligner.parameters() if p.requires_grad]
    if aligner_params:
        groups.append({"params": aligner_params, "lr": config.lr * aligner.lr_scale})
    opt = make_adam(groups, config.lr)
    sources = [source] if isinstance(source, WindowSet) else list(source)
    batches = PairedBatches([*sources, target])
    half = config.batch_size // 2
    n_source = sum(len(s) for s in sources)
    bounds = torch.tensor([len(s) for s in sources]).cumsum(0)
    steps = math.ceil(max(n_source, len(target)) / half)
    total = config.epochs * steps
    history = History()
    saved = _resume(
        checkpoint, {"model": model, "aligner": aligner}, opt, gen, history, config.epochs
    )
    first = _start(reporter, stage, config.epochs, history, saved)
    model.train()
    aligner.train()
    for epoch in range(first, config.epochs):
        perm_s = _cycled_permutation(n_source, steps * half, gen)
        perm_t = _cycled_permutation(len(target), steps * half, gen)
        sums = {"recon": 0.0, "dyn": 0.0, "align": 0.0, "total": 0.0}
        for step in range(steps):
            i_s, i_t = (
                perm_s[step * half : (step + 1) * half],
                perm_t[step * half : (step + 1) * half],
            )
            per_source = _per_set(i_s, bounds)
            x, x_next, a = batches.gather([*per_source, i_t])
            progress = (epoch * steps + step) / max(total - 1, 1)
            counts = len(i_s) if len(sources) == 1 else [len(i) for i in per_source]
            terms = autoencoder_losses(model, aligner, x, x_next, a, counts, config, progress)
            for name, term in (("L_recon", terms.recon), ("L_dyn", terms.dyn)):
                _check(name, term, stage, epoch, step)
            _check("L_align", terms.align, stage, epoch, step)
            opt.zero_grad(set_to_none=True)
            terms.total.backward()
            opt.step()
            sums["recon"] += terms.recon.item()
            sums["dyn"] += terms.dyn.item()
            sums["align"] += terms.align.item()
            sums["total"] += terms.total.item()
        history.add(sums, steps)
        for k, v in aligner.stats.items():
            history.losses.setdefault(f"aligner_{k}", []).append(float(v))
        if checkpoint is not None:
            checkpoint.save(epoch + 1, history.losses, finished=epoch + 1 == config.epochs)
        reporter.advance(stage, history.last())
    reporter.end(stage)
    model.eval()
    aligner.eval()
    return history


@dataclass
class LabelScaler:
    """Standardises labels for training and maps predictions back to SI units."""

    mean: torch.Tensor
    std: torch.Tensor

    @classmethod
    def fit(cls, y: torch.Tensor) -> LabelScaler:
        return cls(y.mean(dim=0), y.std(dim=0).clamp_min(1e-8))

    def forward(self, y: torch.Tensor) -> torch.Tensor:
        return (y - self.mean) / self.std

    def inverse(self, y: torch.Tensor) -> torch.Tensor:
        return y * self.std + self.mean


@dataclass(frozen=True)
class EarlyStopping:
    """Validation for :func:`train_regressor`: score ``val``'s labelled windows after every
    epoch (the training loss's standardised MSE), keep the weights of the best epoch, and stop
    ``patience`` epochs after it."""

    val: list[WindowSet]
    patience: int = 10
    label_scales: list[torch.Tensor] | None = None
    """One (3,) divisor per validation set, as ``train_regressor``'s ``label_scales``."""


@dataclass(frozen=True)
class FineTune:
    """Options of :func:`train_regressor` beyond the baselines' defaults.

    Attributes
    ----------
    params
        The parameters to optimise (default: all of the model's), e.g. the head alone.
    scaler
        A fixed label scaler (default: fitted on the training labels), e.g. the pre-trained
        network's, so that fine-tuning starts from its predictions.
    set_weights
        One loss weight per training set: the MSE becomes the weighted mean over windows.
    early_stopping
        Validation-based early stopping.
    """

    params: list[nn.Parameter] | None = None
    scaler: LabelScaler | None = None
    set_weights: list[float] | None = None
    early_stopping: EarlyStopping | None = None


def weighted_mse(pred: torch.Tensor, target: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """The MSE with each row counted ``weight`` times (weights ≡ 1: ``F.mse_loss``)."""
    per_window = ((pred - target) ** 2).mean(dim=1)
    return (per_window * weight).sum() / weight.sum()


def _gather(
    sets: list[WindowSet],
    owner: torch.Tensor,
    local: torch.Tensor,
    scales: list[torch.Tensor],
    set_weights: list[float] | None,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None, torch.Tensor]:
    """One batch of :func:`train_regressor`: windows, divided labels, loss weights (None
    without ``set_weights``) and each window's robot, from the sets' local indices."""
    xs, ys, ws, ds = [], [], [], []
    for k, s in enumerate(sets):
        sel = local[owner == k]
        if len(sel):
            xs.append(s.x(sel))
            ys.append(s.y(sel) / scales[k])
            ds.append(torch.full((len(sel),), s.domain, dtype=torch.long))
            if set_weights is not None:
                ws.append(torch.full((len(sel),), float(set_weights[k])))
    return torch.cat(xs), torch.cat(ys), torch.cat(ws) if ws else None, torch.cat(ds)


def regression_loss(
    model: nn.Module,
    x: torch.Tensor,
    goal: torch.Tensor,
    weight: torch.Tensor | None,
    *,
    progress: float,
    domain: torch.Tensor,
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """A batch's training loss: the model's own ``training_loss`` where it has one (e.g. the
    ensemble's MSE-then-Gaussian-NLL, :mod:`dadyn.models.ensemble`), else the (weighted) MSE
    of its output; ``progress`` is the epoch's fraction of training, ``domain`` each window's
    robot (0 source, 1 target), ``generator`` what the model draws its randomness from (the
    loop's, saved with its checkpoints, so that a resumed stage draws what it would have)."""
    custom = getattr(model, "training_loss", None)
    if custom is not None:
        return custom(x, goal, progress=progress, weight=weight, domain=domain, generator=generator)
    pred = model(x)
    return weighted_mse(pred, goal, weight) if weight is not None else F.mse_loss(pred, goal)


@torch.no_grad()
def _val_mse(
    model: nn.Module, scaler: LabelScaler, val: list[WindowSet], scales: list[torch.Tensor]
) -> float:
    model.eval()
    preds = [model(s.x()) for s in val]
    ys = [scaler.forward(s.y() / c) for s, c in zip(val, scales, strict=True)]
    model.train()
    return float(F.mse_loss(torch.cat(preds), torch.cat(ys)))


def train_regressor(
    model: nn.Module,
    sets: list[WindowSet],
    config: TrainConfig,
    *,
    seed: int,
    reporter: Reporter | None = None,
    stage: str = "regressor",
    label_scales: list[torch.Tensor] | None = None,
    tune: FineTune | None = None,
    checkpoint: StageCheckpoint | None = None,
) -> tuple[History, LabelScaler]:
    """Train a supervised baseline on the labelled windows of ``sets`` (MSE, standardised
    labels); an epoch is one pass over all of them.

    ``label_scales`` (one (3,) tensor per set) divides each set's labels first, e.g. to train
    on dimensionless velocities; predictions are then in those units. ``tune`` fine-tunes
    (:class:`FineTune`); with early stopping the history has ``val_mse`` per epoch and the
    model ends with the best epoch's weights. ``checkpoint``: as in :func:`train_autoencoder`.
    """
    reporter = reporter or NullReporter()
    tune = tune or FineTune()
    gen = torch.Generator().manual_seed(seed)
    labelled = [s.labelled() for s in sets]
    if sum(len(s) for s in labelled) == 0:
        raise ValueError(f"{stage}: no labelled windows to train on")
    scales = label_scales or [torch.ones(3) for _ in sets]
    owner = torch.cat([torch.full((len(s),), k) for k, s in enumerate(labelled)])
    local = torch.cat([torch.arange(len(s)) for s in labelled])
    scaler = tune.scaler or LabelScaler.fit(
        torch.cat([s.y() / c for s, c in zip(labelled, scales, strict=True)])
    )
    params = tune.params if tune.params is not None else model.parameters()
    opt = make_adam([{"params": params}], config.lr)
    stopper = _Stopper(model, tune.early_stopping, scaler)
    n = len(owner)
    steps = math.ceil(n / config.batch_size)
    history = History()
    saved = _resume(checkpoint, {"model": model}, opt, gen, history, config.epochs)
    if saved is not None:
        stopper.load_state_dict(saved.extra)
    first = _start(reporter, stage, config.epochs, history, saved)
    model.train()
    for epoch in range(first, config.epochs):
        perm = torch.randperm(n, generator=gen)
        total = 0.0
        for step in range(steps):
            idx = perm[step * config.batch_size : (step + 1) * config.batch_size]
            x, y, w, d = _gather(labelled, owner[idx], local[idx], scales, tune.set_weights)
            loss = regression_loss(
                model,
                x,
                scaler.forward(y),
                w,
                progress=epoch / config.epochs,
                domain=d,
                generator=gen,
            )
            _check("L_mse", loss, stage, epoch, step)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            total += loss.item()
        history.add({"mse": total}, steps)
        stop = stopper.after_epoch(history, epoch)
        if checkpoint is not None:
            checkpoint.save(epoch + 1, history.losses, extra=stopper.state_dict(stop))
        reporter.advance(stage, history.last())
        if stop:
            break
    reporter.end(stage)
    stopper.restore()
    model.eval()
    if checkpoint is not None:
        checkpoint.save(len(history.losses["mse"]), history.losses, finished=True)
    return history, scaler


class _Stopper:
    """Keeps the best validation epoch's weights for :func:`train_regressor`."""

    def __init__(
        self,
        model: nn.Module,
        rule: EarlyStopping | None,
        scaler: LabelScaler,
    ) -> None:
        self.model, self.rule, self.scaler = model, rule, scaler
        self.val = [] if rule is None else [s.labelled() for s in rule.val]
        given = None if rule is None else rule.label_scales
        self.scales = given or [torch.ones(3) for _ in self.val]
        if rule is not None and sum(len(s) for s in self.val) == 0:
            raise ValueError("early stopping needs labelled validation windows; none given")
        self.best = math.inf
        self.best_epoch = -1
        self.state: dict[str, torch.Tensor] | None = None

    def after_epoch(self, history: History, epoch: int) -> bool:
        """Score the epoch; True when training should stop."""
        if self.rule is None:
            return False
        mse = _val_mse(self.model, self.scaler, self.val, self.scales)
        history.losses.setdefault("val_mse", []).append(mse)
        if mse < self.best:
            self.best, self.best_epoch = mse, epoch
            self.state = {k: v.detach().clone() for k, v in self.model.state_dict().items()}
        return epoch - self.best_epoch >= self.rule.patience

    def state_dict(self, stop: bool) -> dict[str, Any]:
        """What the next epoch needs of the stopper (and whether training has stopped), for a
        checkpoint."""
        return {
            "best": self.best,
            "best_epoch": self.best_epoch,
            "weights": self.state,
            "stop": stop,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict`'s state (nothing for a finished stage's checkpoint)."""
        if "best" in state:
            self.best, self.best_epoch = float(state["best"]), int(state["best_epoch"])
            self.state = state["weights"]

    def restore(self) -> None:
        if self.state is not None:
            self.model.load_state_dict(self.state)


@torch.no_grad()
def encode(encoder: nn.Module, windows: WindowSet, batch: int = 4096) -> np.ndarray:
    """Latents of every window (W × D) from the frozen encoder."""
    encoder.eval()
    out = [
        encoder(windows.x(torch.arange(i, min(i + batch, len(windows)))))
        for i in range(0, len(windows), batch)
    ]
    return torch.cat(out).numpy() if out else np.zeros((0, 0), dtype=np.float32)


@torch.no_grad()
def predict_regressor(
    model: nn.Module, scaler: LabelScaler, windows: WindowSet, batch: int = 4096
) -> np.ndarray:
    """Predictions in SI units (W × 3) of a trained baseline."""
    model.eval()
    out = [
        scaler.inverse(model(windows.x(torch.arange(i, min(i + batch, len(windows))))))
        for i in range(0, len(windows), batch)
    ]
    return torch.cat(out).numpy()
