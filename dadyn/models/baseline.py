"""The supervised baselines: any registered encoder, then one linear layer to the labels."""

from __future__ import annotations

import torch
from torch import nn

from dadyn.models.encoder import Encoder


class Regressor(nn.Module):
    """Regresses (vx, vy, wz) from a (T × F) window: ``Linear(encoder(x))``.

    With the ``cnn`` encoder without dense layers (``dense=False``) this is the paper's
    supervised baseline: Conv1d, max-pooling, ReLU, one linear layer.
    """

    gives_variance = False
    """Whether the network also predicts a variance (the ensemble does; this one does not)."""

    def __init__(self, encoder: Encoder, *, n_outputs: int = 3) -> None:
        super().__init__()
        self.encoder = encoder
        self.out = nn.Linear(encoder.latent_dim, n_outputs)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(self.encoder(x))
