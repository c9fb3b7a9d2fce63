"""Maximum mean discrepancy with a Gaussian (RBF) kernel: the paper's alignment term."""

from __future__ import annotations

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


def median_bandwidth(x: torch.Tensor, y: torch.Tensor) -> float:
    """Median heuristic: σ = median pairwise Euclidean distance of the pooled sample.

    Computed without gradient over the distinct pairs (i < j); for an even count, the mean of
    the two middle values, as numpy's median (found by one partial sort of the squared
    distances: the square root keeps their order).
    """
    with torch.no_grad():
        z = torch.cat([x, y]).detach()
        n = z.shape[0]
        i, j = torch.triu_indices(n, n, offset=1, device=z.device)
        d2 = squared_distances(z, z)[i, j].double().cpu().numpy()
    m = d2.size
    if m == 0:
        return 1.0
    mid = [(m - 1) // 2, m // 2]
    part = np.partition(d2, mid)
    sigma = float(np.sqrt(part[mid]).mean())
    return sigma if sigma > 0 else 1.0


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
    if x.ndim != 2 or y.ndim != 2 or x.shape[1] != y.shape[1]:
        raise ValueError(
            f"mmd2 needs two (n, D) batches of one D, got {tuple(x.shape)} and {tuple(y.shape)}"
        )
    m, n = x.shape[0], y.shape[0]
    if unbiased and (m < 2 or n < 2):
        raise ValueError("the unbiased MMD estimate needs at least 2 samples per domain")
    dxx, dyy, dxy = squared_distances(x, x), squared_distances(y, y), squared_distances(x, y)
    total = x.new_zeros(())
    for sigma in sigmas:
        gamma = 1.0 / (2.0 * sigma * sigma)
        kxx, kyy, kxy = (-gamma * dxx).exp(), (-gamma * dyy).exp(), (-gamma * dxy).exp()
        if unbiased:
            exx = (kxx.sum() - kxx.diagonal().sum()) / (m * (m - 1))
            eyy = (kyy.sum() - kyy.diagonal().sum()) / (n * (n - 1))
        else:
            exx, eyy = kxx.mean(), kyy.mean()
        total = total + exx + eyy - 2.0 * kxy.mean()
    return total / len(sigmas)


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

    def __init__(self, config: MmdConfig | None = None) -> None:
        super().__init__()
        self.config = config if config is not None else MmdConfig()

    def bandwidths(self, z_source: torch.Tensor, z_target: torch.Tensor) -> list[float]:
        """The σ values for this batch."""
        c = self.config
        if c.bandwidth == "fixed":
            return [c.sigma]
        if c.bandwidth == "median":
            return [median_bandwidth(z_source, z_target)]
        scale = median_bandwidth(z_source, z_target) if c.relative else 1.0
        return [s * scale for s in c.sigmas]

    def forward(
        self, z_source: torch.Tensor, z_target: torch.Tensor, *, progress: float = 0.0
    ) -> torch.Tensor:
        sigmas = self.bandwidths(z_source, z_target)
        self.stats = {"sigma": sigmas[0]}
        return mmd2(z_source, z_target, sigmas, unbiased=self.config.estimator == "unbiased")
