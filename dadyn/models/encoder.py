"""The Encoder interface: a window of features ``x`` (B × T × F) to a latent ``z`` (B × D)."""

from __future__ import annotations

from abc import abstractmethod

import torch
from torch import nn

from dadyn.plugin import Plugin


class Encoder(Plugin, nn.Module):
    """Maps windows of sensor and actuation features to latent vectors.

    Implementations are built by ``from_config(config, n_features=F, window=T)``.
    """

    @property
    @abstractmethod
    def latent_dim(self) -> int:
        """Size D of the latent vector."""

    @abstractmethod
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Encode ``x`` of shape (B, T, F) into (B, D)."""
