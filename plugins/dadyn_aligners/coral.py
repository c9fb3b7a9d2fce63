"""CORAL (Sun & Saenko, 2016): the distance between the robots' latent covariances."""

from __future__ import annotations

import torch

from dadyn.models.aligner import Aligner
from dadyn.plugin import PluginConfig
from dadyn.stats import check_pair, covariance


def coral_loss(z_source: torch.Tensor, z_target: torch.Tensor) -> torch.Tensor:
    """‖C_S − C_T‖_F² / (4 d²) between the batches' sample covariances."""
    check_pair(z_source, z_target, "coral_loss")
    d = z_source.shape[1]
    diff = covariance(z_source) - covariance(z_target)
    return (diff * diff).sum() / (4.0 * d * d)


class CoralConfig(PluginConfig):
    """CORAL has no parameters."""


class CoralAligner(Aligner):
    """Matches second-order statistics: ‖C_S − C_T‖_F² / (4 d²).

    It is blind to a difference in means (a pure translation of one robot's latents costs
    nothing) and, unlike KL, it is not scale-free: shrinking both robots' latents shrinks it.
    """

    name = "coral"
    Config = CoralConfig
    config: CoralConfig

    def forward(
        self, z_source: torch.Tensor, z_target: torch.Tensor, *, progress: float = 0.0
    ) -> torch.Tensor:
        self.check_batches(z_source, z_target)
        return coral_loss(z_source, z_target)
