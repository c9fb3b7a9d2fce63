"""Label-free calibration of a row's predictive std (``calibration = none | split | weighted``).

A row's std is scaled per component by one factor, chosen so that its central Gaussian
interval at ``calibration_level`` covers that fraction of windows, from conformal scores on
the source's labelled validation windows, the normalised residuals ``|y − μ| / σ``:

- ``split``: the conformal quantile, the ⌈(n + 1)·level⌉-th smallest of the n scores
  (split conformal prediction: coverage ≥ level on exchangeable data);
- ``weighted``: the weighted conformal quantile of Tibshirani, Barber, Candès and Ramdas
  (2019, "Conformal prediction under covariate shift"): the scores weighted by the density
  ratio w(x) = p_target(x) / p_source(x) of a domain classifier
  (:func:`dadyn.selection.weights.importance_weights`) told source validation windows from the
  target's training windows, whose labels are never read; the test point's own mass sits at
  +∞ with the mean source weight (the ratio at a test window is not one factor per row).

The factor is ``q / z_{(1+level)/2}``: it makes the std's ``level`` interval the conformal one.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import torch
from scipy.stats import norm

from dadyn.data.dataset import TransferDataset
from dadyn.data.windows import WindowSet
from dadyn.errors import DadynError
from dadyn.evaluate import COMPONENTS
from dadyn.experiment.config import ExperimentConfig
from dadyn.experiment.context import RowContext
from dadyn.experiment.rows import FittedRow
from dadyn.experiment.selection_inputs import input_summary
from dadyn.selection.weights import effective_sample_size, importance_weights

MAX_WEIGHT_WINDOWS = 2000
"""Target windows (a seeded subsample when more) the domain classifier sees."""


def min_windows(level: float) -> int:
    """The fewest calibration scores whose conformal quantile at ``level`` is finite:
    ⌈(n + 1)·level⌉ ≤ n."""
    n = 1
    while math.ceil((n + 1) * level) > n:
        n += 1
    return n


def check_calibration(config: ExperimentConfig, data: TransferDataset) -> None:
    """Refuse a calibration the source's validation windows cannot give, before training.

    Raises
    ------
    DadynError
        Fewer labelled source validation windows than :func:`min_windows` of the level.
    """
    if config.calibration == "none":
        return
    n = len(data.source.splits["val"].labelled())
    need = min_windows(config.calibration_level)
    if n < need:
        raise DadynError(
            f"calibration={config.calibration} at calibration_level={config.calibration_level:g} "
            f"needs at least {need} labelled source validation windows, the source "
            f"{data.source.robot!r} has {n}: lower calibration_level, give the source more "
            "validation recordings, or set calibration=none"
        )


def conformal_quantile(
    scores: np.ndarray, level: float, weights: np.ndarray | None = None
) -> float:
    """The (weighted) conformal quantile of ``scores`` at ``level``; +∞ where the mass left
    at +∞ for the test point exceeds 1 − level."""
    r = np.asarray(scores, dtype=np.float64)
    order = np.argsort(r)
    r = r[order]
    if weights is None:
        k = math.ceil((len(r) + 1) * level)
        return float(r[k - 1]) if k <= len(r) else math.inf
    w = np.asarray(weights, dtype=np.float64)[order]
    mass = np.cumsum(w) / (w.sum() + w.mean())
    k = int(np.searchsorted(mass, level, side="left"))
    return float(r[k]) if k < len(r) else math.inf


def _subsample(ws: WindowSet, n: int, seed: int) -> WindowSet:
    if len(ws) <= n:
        return ws
    gen = torch.Generator().manual_seed(seed)
    return ws.subset(torch.randperm(len(ws), generator=gen)[:n].sort().values)


def source_weights(ctx: RowContext) -> np.ndarray:
    """The density ratio at each labelled source validation window (cached per run)."""
    key = ("calibration", "weights")
    if key not in ctx.cache:
        val = ctx.data.source.splits["val"].labelled()
        target = _subsample(ctx.data.target.splits["train"], MAX_WEIGHT_WINDOWS, ctx.config.seed)
        ctx.cache[key] = importance_weights(
            input_summary(val.x()), input_summary(target.x()), seed=ctx.config.seed
        )
    return ctx.cache[key]  # type: ignore[return-value]


def factors(
    scores: np.ndarray, level: float, weights: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """Per component (columns of ``scores``): the std factor and whether its quantile was
    unbounded (then the largest score stands in for it)."""
    z = norm.ppf(0.5 + level / 2)
    out, unbounded = np.full(len(COMPONENTS), np.nan), np.zeros(len(COMPONENTS), bool)
    for j in range(len(COMPONENTS)):
        col = scores[:, j]
        if np.isnan(col).all():
            continue
        q = conformal_quantile(col, level, weights)
        if math.isinf(q):
            q, unbounded[j] = float(np.max(col)), True
        out[j] = q / z
    return out, unbounded


def calibrated(fitted: FittedRow, ctx: RowContext) -> FittedRow:
    """``fitted`` with its std scaled as ``config.calibration`` says; the factors, any
    unbounded weighted quantile and the weights' effective sample size (Kish) in its stats.
    Rows without a std are returned as they are."""
    method, level = ctx.config.calibration, ctx.config.calibration_level
    if method == "none" or fitted.predict_std is None:
        return fitted
    val = ctx.data.source.splits["val"].labelled()
    y = (val.y() / ctx.divisor(val)).numpy().astype(np.float64)
    std = fitted.predict_std(val).astype(np.float64)
    scores = np.abs(y - fitted.predict(val)) / std
    weights = source_weights(ctx) if method == "weighted" else None
    scale, unbounded = factors(scores, level, weights)
    base = fitted.predict_std

    def predict_std(ws: WindowSet) -> np.ndarray:
        return (base(ws) * scale).astype(np.float32)

    stats = {f"calibration_{c}": float(scale[j]) for j, c in enumerate(COMPONENTS)}
    stats |= {f"calibration_unbounded_{c}": 1.0 for j, c in enumerate(COMPONENTS) if unbounded[j]}
    if weights is not None:
        stats["calibration_ess"] = effective_sample_size(weights)
    return dataclasses.replace(fitted, predict_std=predict_std, stats={**fitted.stats, **stats})
