"""The paper's 1D-CNN encoder: Conv1d, max-pooling, dense layers, latent.

Without the dense layers (``dense=False``) the latent is the flattened pooled map, which with
one linear layer on top is the paper's supervised regressor (:mod:`dadyn.models.baseline`).
"""

from __future__ import annotations

import torch
from pydantic import Field
from torch import nn

from dadyn.models.encoder import Encoder
from dadyn.models.pooling import max_pool1d
from dadyn.plugin import PluginConfig


class CnnConfig(PluginConfig):
    """Sizes of the CNN encoder."""

    channels: int = Field(default=32, gt=0, description="Conv1d output channels")
    kernel_size: int = Field(default=5, gt=0, description="Conv1d kernel (samples)")
    pool: int = Field(default=2, gt=0, description="max-pooling factor")
    hidden: int = Field(default=64, gt=0, description="dense layer width")
    latent_dim: int = Field(default=16, gt=0, description="size of the latent vector")
    dense: bool = Field(
        default=True,
        description="dense layers after pooling; false: the latent is the flattened pooled "
        "map (channels × pooled length; hidden and latent_dim unused)",
    )
    last_sample: bool = Field(
        default=False,
        description="append the window's last (standardised) sample to the flattened pooled "
        "map, before the dense layers: the state where the label is taken",
    )


class CnnEncoder(Encoder):
    """Short-term temporal patterns by one Conv1d, then pooled and compressed to a latent."""

    name = "cnn"
    Config = CnnConfig

    def __init__(self, config: CnnConfig, *, n_features: int, window: int) -> None:
        super().__init__()
        self.config = config
        if window < config.pool:
            raise ValueError(f"window {window} is shorter than the pooling factor {config.pool}")
        self.conv = nn.Conv1d(
            n_features, config.channels, config.kernel_size, padding=config.kernel_size // 2
        )
        pooled = (window + 2 * (config.kernel_size // 2) - config.kernel_size + 1) // config.pool
        flat = config.channels * pooled + (n_features if config.last_sample else 0)
        self._latent_dim = config.latent_dim if config.dense else flat
        self.head: nn.Module = (
            nn.Sequential(
                nn.Flatten(),
                nn.Linear(flat, config.hidden),
                nn.ReLU(),
                nn.Linear(config.hidden, config.latent_dim),
            )
            if config.dense
            else nn.Flatten()
        )

    @property
    def latent_dim(self) -> int:
        return self._latent_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = torch.relu(max_pool1d(self.conv(x.transpose(1, 2)), self.config.pool)).flatten(1)
        return self.head(self.with_last_sample(h, x, self.config.last_sample))
