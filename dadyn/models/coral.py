"""CORAL (Sun & Saenko, 2016): the distance between the robots' latent covariances."""

from __future__ import annotations

import torch

from dadyn.models.aligner import Aligner
from dadyn.plugin import PluginConfig


def covariance(z: torch.Tensor) -> torch.Tensor:
    """Sample covariance (D × D, denominator n − 1) of a batch ``z`` (n × D)."""
    n = z.shape[0]
    if n < 2:
        raise ValueError(f"a covariance needs at least 2 samples, got {n}")
    centred = z - z.mean(dim=0)
    return centred.T @ centred / (n - 1)


def coral_loss(z_source: torch.Tensor, z_target: torch.Tensor) -> torch.Tensor:
    """‖C_S − C_T‖_F² / (4 d²) between the batches' sample covariances."""
    if z_source.ndim != 2 or z_target.ndim != 2 or z_source.shape[1] != z_target.shape[1]:
        raise ValueError(
            "the coral aligner needs two (n, D) batches of one D, got "
            f"{tuple(z_source.shape)} and {tuple(z_target.shape)}"
        )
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

    def __init__(self, config: CoralConfig | None = None, *, latent_dim: int | None = None) -> None:
        super().__init__(latent_dim=latent_dim)
        self.config = config if config is not None else CoralConfig()

    def forward(
        self, z_source: torch.Tensor, z_target: torch.Tensor, *, progress: float = 0.0
    ) -> torch.Tensor:
        return coral_loss(z_source, z_target)
