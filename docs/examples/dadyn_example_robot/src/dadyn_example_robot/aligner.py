"""The ``moments`` aligner: match the mean and the spread of each latent coordinate.

``L = ‖μ_S − μ_T‖² + w · ‖σ_S − σ_T‖²`` over the latent coordinates, from each robot's batch.
Zero for two batches of one distribution (up to sampling noise), growing with a shift or a
scaling of either robot's latents, and differentiable in both batches. It sees only the first
two moments per coordinate: a weaker critic than MMD, kept small for the example.
"""

from __future__ import annotations

import torch
from pydantic import Field

from dadyn.models.aligner import Aligner
from dadyn.plugin import PluginConfig


class MomentConfig(PluginConfig):
    """Weight of the spread term."""

    spread_weight: float = Field(default=1.0, ge=0, description="w, the weight of ‖σ_S − σ_T‖²")


class MomentAligner(Aligner):
    """Squared distance between the two batches' per-coordinate means and standard deviations."""

    name = "moments"
    Config = MomentConfig
    config: MomentConfig

    def forward(
        self, z_source: torch.Tensor, z_target: torch.Tensor, *, progress: float = 0.0
    ) -> torch.Tensor:
        self.check_batches(z_source, z_target)
        mean = (z_source.mean(0) - z_target.mean(0)).pow(2).sum()
        spread = (z_source.std(0) - z_target.std(0)).pow(2).sum()
        self.stats = {"mean_term": mean.item(), "spread_term": spread.item()}
        return mean + self.config.spread_weight * spread
