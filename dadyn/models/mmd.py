"""Maximum mean discrepancy with a Gaussian (RBF) kernel: the paper's alignment term."""

from __future__ import annotations

import functools
from typing import Literal

import numpy as np
import torch
from pydantic import Field, model_validator

from dadyn.models.aligner import Aligner
from dadyn.plugin import PluginConfig


def squared_distances(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Pairwise squared Euclidean distances ‖x_i − y_j‖² (m × n), differentiable everywhere."""
    xx = (x * x).sum(dim=1, keepdim=True)
    yy = (y * y).sum(dim=1, keepdim=True)
    return (xx + yy.T - 2.0 * x @ y.T).clamp_min(0.0)


@functools.lru_cache(maxsize=8)
def _distinct_pairs(n: int) -> torch.Tensor:
    """Flat indices ``i·n + j`` of the pairs i < j of an (n × n) matrix."""
    i, j = torch.triu_indices(n, n, offset=1)
    return i * n + j


def pooled_median(d2: torch.Tensor) -> float:
    """Median heuristic from the pooled sample's squared distances ``d2`` (N × N): the median
    Euclidean distance over the distinct pairs (i < j); for an even count, the mean of the two
    middle values, as numpy's median.

    Found by one partial sort of the squared distances (the square root keeps their order).
    """
    n = d2.shape[0]
    pairs = d2.detach().reshape(-1)[_distinct_pairs(n).to(d2.device)].double().cpu().numpy()
    m = pairs.size
    if m == 0:
        return 1.0
    mid = [(m - 1) // 2, m // 2]
    sigma = float(np.sqrt(np.partition(pairs, mid)[mid]).mean())
    return sigma if sigma > 0 else 1.0


def median_bandwidth(x: torch.Tensor, y: torch.Tensor) -> float:
    """Median heuristic: σ = median pairwise Euclidean distance of the pooled sample
    (see :func:`pooled_median`), computed without gradient."""
    with torch.no_grad():
        z = torch.cat([x, y]).detach()
        return pooled_median(squared_distances(z, z))


def pooled_mmd2(
    d2: torch.Tensor, m: int, sigmas: list[float] | tuple[float, ...], *, unbiased: bool = False
) -> torch.Tensor:
    """Squared MMD from the squared distances ``d2`` (N × N) of the pooled sample whose first
    ``m`` rows are one domain and the rest the other (see :func:`mmd2`).

    Each kernel matrix is reduced to its four block sums by one product with the (N × 2)
    domain indicator, so no block is sliced or copied.
    """
    n = d2.shape[0] - m
    member = d2.new_zeros(d2.shape[0], 2)
    member[:m, 0] = 1.0
    member[m:, 1] = 1.0
    within = (m * (m - 1), n * (n - 1)) if unbiased else (m * m, n * n)
    total = d2.new_zeros(())
    for sigma in sigmas:
        k = (d2 * (-1.0 / (2.0 * sigma * sigma))).exp()
        block = member.T @ (k @ member)
        sxx, syy, sxy = block[0, 0], block[1, 1], block[0, 1] + block[1, 0]
        if unbiased:
            diag = k.diagonal()
            sxx, syy = sxx - diag[:m].sum(), syy - diag[m:].sum()
        total = total + sxx / within[0] + syy / within[1] - sxy / (m * n)
    return total / len(sigmas)


def mmd2(
    x: torch.Tensor,
    y: torch.Tensor,
    sigmas: list[float] | tuple[float, ...],
    *,
    unbiased: bool = False,
) -> torch.Tensor:
    """Squared MMD between samples ``x`` (m × D) and ``y`` (n × D).

    The kernel is ``k(a, b) = exp(−‖a − b‖² / (2σ²))`` on the squared Euclidean distance,
    averaged over ``sigmas``. The biased estimate is the V-statistic (all pairs, diagonal
    included); the unbiased one leaves the within-sample diagonals out.
    """
    d2 = _pooled_distances(x, y, unbiased)
    return pooled_mmd2(d2, x.shape[0], sigmas, unbiased=unbiased)


def _pooled_distances(x: torch.Tensor, y: torch.Tensor, unbiased: bool) -> torch.Tensor:
    """Squared distances of the pooled sample ``[x; y]``, after checking the two batches."""
    if x.ndim != 2 or y.ndim != 2 or x.shape[1] != y.shape[1]:
        raise ValueError(
            f"mmd2 needs two (n, D) batches of one D, got {tuple(x.shape)} and {tuple(y.shape)}"
        )
    if unbiased and (x.shape[0] < 2 or y.shape[0] < 2):
        raise ValueError("the unbiased MMD estimate needs at least 2 samples per domain")
    z = torch.cat([x, y])
    return squared_distances(z, z)


class MmdConfig(PluginConfig):
    """Kernel bandwidth and estimator of the MMD aligner."""

    bandwidth: Literal["median", "fixed", "multi"] = Field(
        default="median",
        description="median heuristic on the pooled batch, a fixed σ, or several σ averaged",
    )
    sigma: float = Field(default=1.0, gt=0, description="σ when bandwidth='fixed'")
    sigmas: tuple[float, ...] = Field(
        default=(0.5, 1.0, 2.0, 4.0),
        description="σ values when bandwidth='multi' (multiples of the median σ if relative)",
    )
    relative: bool = Field(
        default=True, description="with bandwidth='multi', scale sigmas by the median σ"
    )
    estimator: Literal["biased", "unbiased"] = "biased"

    @model_validator(mode="after")
    def _check(self) -> MmdConfig:
        if not self.sigmas or any(s <= 0 for s in self.sigmas):
            raise ValueError("sigmas must be a non-empty list of positive numbers")
        return self


class MmdAligner(Aligner):
    """RBF-kernel MMD² between the robots' latent batches (the paper's L_mmd).

    The σ used at each call is kept in ``stats['sigma']`` (the first σ when several).
    """

    name = "mmd"
    Config = MmdConfig

    def __init__(self, config: MmdConfig | None = None, *, latent_dim: int | None = None) -> None:
        super().__init__(latent_dim=latent_dim)
        self.config = config if config is not None else MmdConfig()

    def bandwidths(self, z_source: torch.Tensor, z_target: torch.Tensor) -> list[float]:
        """The σ values for this batch."""
        with torch.no_grad():
            z = torch.cat([z_source, z_target]).detach()
            return self._bandwidths(squared_distances(z, z))

    def _bandwidths(self, d2: torch.Tensor) -> list[float]:
        c = self.config
        if c.bandwidth == "fixed":
            return [c.sigma]
        if c.bandwidth == "median":
            return [pooled_median(d2)]
        scale = pooled_median(d2) if c.relative else 1.0
        return [s * scale for s in c.sigmas]

    def forward(
        self, z_source: torch.Tensor, z_target: torch.Tensor, *, progress: float = 0.0
    ) -> torch.Tensor:
        unbiased = self.config.estimator == "unbiased"
        d2 = _pooled_distances(z_source, z_target, unbiased)
        sigmas = self._bandwidths(d2)
        self.stats = {"sigma": sigmas[0]}
        return pooled_mmd2(d2, z_source.shape[0], sigmas, unbiased=unbiased)
