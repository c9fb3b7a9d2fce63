"""The Encoder interface: a window of features ``x`` (B × T × F) to a latent ``z`` (B × D)."""

from __future__ import annotations

from abc import abstractmethod
from typing import Any, Self

import torch
from torch import nn

from dadyn.plugin import Plugin, PluginConfig


class Encoder(Plugin, nn.Module):
    """Maps windows of sensor and actuation features to latent vectors.

    What the experiment and the conformance checks (:func:`dadyn.testing.check_encoder`)
    rely on, all declared here:

    - the constructor is ``(config, *, n_features: int, window: int)``, built by
      :meth:`from_config` with the data's feature count F and window length T;
    - :attr:`latent_dim`: the size D of the latent, a positive int, known once built (the
      aligner and the heads are sized from it);
    - ``forward(x)`` maps (B, T, F) to (B, D), each window independently of the rest of its
      batch in eval mode, differentiably in ``x`` and in every parameter.
    """

    @classmethod
    def from_config(
        cls, config: PluginConfig | None = None, *, n_features: int, window: int, **kwargs: Any
    ) -> Self:
        """Build the encoder for windows of ``window`` samples of ``n_features`` features."""
        return super().from_config(config, n_features=n_features, window=window, **kwargs)

    def check_sizes(self, n_features: int, window: int) -> None:
        """Refuse a non-positive feature count or window length, naming the encoder."""
        if n_features <= 0 or window <= 0:
            raise ValueError(
                f"{self.name} encoder needs positive n_features and window, "
                f"got {n_features} and {window}"
            )

    @staticmethod
    def with_last_sample(pooled: torch.Tensor, x: torch.Tensor, enabled: bool) -> torch.Tensor:
        """``pooled`` features (B, P) followed by the window's last sample ``x[:, -1]`` (B, F)
        when ``enabled``: the state at the window's end, where the label is taken, which
        pooling over the whole window averages away."""
        return torch.cat([pooled, x[:, -1]], dim=1) if enabled else pooled

    @property
    @abstractmethod
    def latent_dim(self) -> int:
        """Size D of the latent vector."""

    @abstractmethod
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Encode ``x`` of shape (B, T, F) into (B, D)."""
