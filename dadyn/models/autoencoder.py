"""The paper's autoencoder: a shared encoder, one decoder per domain and a dynamics head."""

from __future__ import annotations

import torch
from torch import nn

from dadyn.models.encoder import Encoder


class Decoder(nn.Module):
    """Two fully connected layers from a latent back to a (T × F) window."""

    def __init__(self, latent_dim: int, hidden: int, window: int, n_features: int) -> None:
        super().__init__()
        self.window, self.n_features = window, n_features
        self.net = nn.Sequential(
            nn.Linear(latent_dim, hidden), nn.ReLU(), nn.Linear(hidden, window * n_features)
        )

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return self.net(z).view(-1, self.window, self.n_features)


class DynamicsHead(nn.Module):
    """f(z_t, a_t) → ẑ_{t+1}: how the latent state evolves under the fin commands."""

    def __init__(self, latent_dim: int, action_dim: int, hidden: int) -> None:
        super().__init__()
        self.net = nn.Sequential(
            nn.Linear(latent_dim + action_dim, hidden), nn.ReLU(), nn.Linear(hidden, latent_dim)
        )

    def forward(self, z: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([z, a], dim=1))


class Autoencoder(nn.Module):
    """Encoder + per-domain decoders + dynamics head.

    Parameters
    ----------
    encoder
        Any registered :class:`Encoder`.
    n_domains
        Number of robots; sample i is decoded by decoder ``domain[i]`` (source 0, target 1,
        any further source robots 2, 3, ...: the domains of the run's dataset).
    window, n_features, action_dim
        Input window shape and action size.
    hidden
        Width of the decoders' and the dynamics head's hidden layers.
    """

    def __init__(
        self,
        encoder: Encoder,
        *,
        n_domains: int,
        window: int,
        n_features: int,
        action_dim: int,
        hidden: int = 128,
    ) -> None:
        super().__init__()
        self.encoder = encoder
        d = encoder.latent_dim
        self.decoders = nn.ModuleList(
            Decoder(d, hidden, window, n_features) for _ in range(n_domains)
        )
        self.dynamics = DynamicsHead(d, action_dim, hidden)
