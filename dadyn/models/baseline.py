"""The paper's supervised baseline: Conv1d, max-pooling and a fully connected output."""

from __future__ import annotations

import torch
from torch import nn

from dadyn.models.pooling import max_pool1d


class CnnRegressor(nn.Module):
    """Regresses (vx, vy, wz) from a (T × F) window; trained target-only, source-only or joint."""

    def __init__(
        self,
        *,
        n_features: int,
        window: int,
        n_outputs: int = 3,
        channels: int = 32,
        kernel_size: int = 5,
        pool: int = 2,
    ) -> None:
        super().__init__()
        self.conv = nn.Conv1d(n_features, channels, kernel_size, padding=kernel_size // 2)
        self.pool = pool
        pooled = (window + 2 * (kernel_size // 2) - kernel_size + 1) // pool
        self.out = nn.Linear(channels * pooled, n_outputs)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = torch.relu(max_pool1d(self.conv(x.transpose(1, 2)), self.pool))
        return self.out(h.flatten(1))
