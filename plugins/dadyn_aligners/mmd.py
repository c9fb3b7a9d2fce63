"""Maximum mean discrepancy with a Gaussian (RBF) kernel: the paper's alignment term."""

from __future__ import annotations

from typing import Literal

import torch
from pydantic import Field, model_validator

from dadyn.models.aligner import Aligner
from dadyn.plugin import PluginConfig
from dadyn.stats import pooled_distances, pooled_median, pooled_mmd2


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
    config: MmdConfig

    def _bandwidths(self, d2: torch.Tensor) -> list[float]:
        """The σ values for the pooled batch whose squared distances are ``d2``."""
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
        self.check_batches(z_source, z_target)
        unbiased = self.config.estimator == "unbiased"
        d2 = pooled_distances(z_source, z_target, unbiased=unbiased)
        sigmas = self._bandwidths(d2)
        self.stats = {"sigma": sigmas[0]}
        return pooled_mmd2(d2, z_source.shape[0], sigmas, unbiased=unbiased)
