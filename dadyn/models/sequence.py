"""Sequence encoders: GRU, LSTM and Transformer, each a window (B, T, F) → latent (B, D).

They share the CNN encoder's interface (``from_config(config, n_features=F, window=T)``,
``latent_dim``) and default to small sizes that train in seconds on two CPU cores. The
recurrent encoders read the window in time order and keep the top layer's last hidden state,
the state at the window's last sample, where the label is taken. The Transformer adds
sinusoidal positions (it would otherwise be blind to the order of the samples) and pools its
outputs over time.
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import torch
from pydantic import Field
from torch import nn

from dadyn.models.encoder import Encoder
from dadyn.plugin import PluginConfig


class RecurrentConfig(PluginConfig):
    """Sizes of a recurrent encoder."""

    hidden: int = Field(default=32, gt=0, description="hidden state size")
    layers: int = Field(default=1, gt=0, description="stacked recurrent layers")
    dropout: float = Field(
        default=0.0, ge=0, lt=1, description="dropout between stacked layers (layers > 1)"
    )
    latent_dim: int = Field(default=16, gt=0, description="size of the latent vector")
    last_sample: bool = Field(
        default=False,
        description="append the window's last (standardised) sample to the final hidden state "
        "before the linear map to the latent",
    )


class GruConfig(RecurrentConfig):
    """Sizes of the GRU encoder."""


class LstmConfig(RecurrentConfig):
    """Sizes of the LSTM encoder."""


class _RecurrentEncoder(Encoder):
    """A recurrent layer stack over the window, then a linear map of its last state."""

    rnn_type: ClassVar[type[nn.GRU] | type[nn.LSTM]]

    def __init__(self, config: RecurrentConfig, *, n_features: int, window: int) -> None:
        super().__init__()
        self.check_sizes(n_features, window)
        self.config = config
        self.rnn = self.rnn_type(
            n_features,
            config.hidden,
            num_layers=config.layers,
            dropout=config.dropout if config.layers > 1 else 0.0,
            batch_first=True,
        )
        extra = n_features if config.last_sample else 0
        self.head = nn.Linear(config.hidden + extra, config.latent_dim)

    @property
    def latent_dim(self) -> int:
        return self.config.latent_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out, _ = self.rnn(x)
        return self.head(self.with_last_sample(out[:, -1], x, self.config.last_sample))


class GruEncoder(_RecurrentEncoder):
    """A GRU over the window; the latent is a linear map of its final hidden state."""

    name = "gru"
    Config = GruConfig
    rnn_type = nn.GRU


class LstmEncoder(_RecurrentEncoder):
    """An LSTM over the window; the latent is a linear map of its final hidden state."""

    name = "lstm"
    Config = LstmConfig
    rnn_type = nn.LSTM


def sinusoidal_positions(length: int, dim: int) -> torch.Tensor:
    """The Transformer's fixed position code (length × dim): sin on even, cos on odd columns."""
    pos = torch.arange(length, dtype=torch.float32).unsqueeze(1)
    freq = torch.exp(torch.arange(0, dim, 2, dtype=torch.float32) * (-math.log(10000.0) / dim))
    code = torch.zeros(length, dim)
    code[:, 0::2] = torch.sin(pos * freq)
    code[:, 1::2] = torch.cos(pos * freq[: dim // 2])
    return code


class TransformerConfig(PluginConfig):
    """Sizes of the Transformer encoder."""

    d_model: int = Field(default=32, gt=0, description="width of the attention layers")
    heads: int = Field(default=4, gt=0, description="attention heads (must divide d_model)")
    layers: int = Field(default=1, gt=0, description="encoder layers")
    feedforward: int = Field(default=64, gt=0, description="feed-forward width per layer")
    dropout: float = Field(default=0.0, ge=0, lt=1, description="dropout in each layer")
    pool: Literal["mean", "last"] = Field(
        default="mean", description="latent from the time-averaged outputs or the last one"
    )
    latent_dim: int = Field(default=16, gt=0, description="size of the latent vector")
    last_sample: bool = Field(
        default=False,
        description="append the window's last (standardised) sample to the pooled output "
        "before the linear map to the latent",
    )


class TransformerEncoder(Encoder):
    """Self-attention over the window's samples, pooled over time to a latent."""

    name = "transformer"
    Config = TransformerConfig

    def __init__(self, config: TransformerConfig, *, n_features: int, window: int) -> None:
        super().__init__()
        self.check_sizes(n_features, window)
        if config.d_model % config.heads:
            raise ValueError(
                f"transformer d_model {config.d_model} is not divisible by heads {config.heads}"
            )
        self.config = config
        self.embed = nn.Linear(n_features, config.d_model)
        self.register_buffer(
            "positions", sinusoidal_positions(window, config.d_model), persistent=False
        )
        layer = nn.TransformerEncoderLayer(
            config.d_model,
            config.heads,
            dim_feedforward=config.feedforward,
            dropout=config.dropout,
            batch_first=True,
        )
        self.layers = nn.TransformerEncoder(layer, config.layers, enable_nested_tensor=False)
        extra = n_features if config.last_sample else 0
        self.head = nn.Linear(config.d_model + extra, config.latent_dim)

    @property
    def latent_dim(self) -> int:
        return self.config.latent_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        t = x.shape[1]
        pos = self.positions
        if t > pos.shape[0]:
            pos = sinusoidal_positions(t, self.config.d_model).to(x.device)
        h = self.layers(self.embed(x) + pos[:t].to(x.dtype))
        pooled = h.mean(dim=1) if self.config.pool == "mean" else h[:, -1]
        return self.head(self.with_last_sample(pooled, x, self.config.last_sample))
