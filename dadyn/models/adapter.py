"""A residual adapter: a frozen pre-trained baseline plus a small head trained on a new robot.

With a minute of the target's labels, fine-tuning a whole network overfits and fitting its
last layer cannot move what the encoder sees. The adapter (MosaicIMU's recipe for a new
carrier) keeps the base network frozen and learns only (a) a per-feature affine map of the
inputs, initialised to the identity (the base's normalisation statistics, re-learned for the
new robot), and (b) a residual: a small MLP of the window's last sample and the base's
prediction, whose last layer starts at zero, so training starts from the base's predictions.
"""

from __future__ import annotations

import torch
from torch import nn


class ResidualAdapter(nn.Module):
    """``base(a ⊙ x + b) + mlp([a ⊙ x_T + b, base(·)])`` with ``base`` frozen.

    Parameters
    ----------
    base
        A trained baseline mapping (B, T, F) windows to (B, 3) standardised labels; its
        parameters are frozen here.
    n_features
        F.
    hidden
        Width of the residual MLP.
    """

    def __init__(self, base: nn.Module, n_features: int, *, hidden: int = 16) -> None:
        super().__init__()
        self.base = base
        for p in self.base.parameters():
            p.requires_grad_(False)
        self.gain = nn.Parameter(torch.ones(n_features))
        self.shift = nn.Parameter(torch.zeros(n_features))
        self.residual = nn.Sequential(
            nn.Linear(n_features + 3, hidden), nn.Tanh(), nn.Linear(hidden, 3)
        )
        nn.init.zeros_(self.residual[-1].weight)
        nn.init.zeros_(self.residual[-1].bias)

    @property
    def gives_variance(self) -> bool:
        """Whether the base gives a predictive variance (then the adapter passes it on)."""
        return bool(self.base.gives_variance)

    def adapted_parameters(self) -> list[nn.Parameter]:
        """What training may change: the input affine map and the residual MLP."""
        return [self.gain, self.shift, *self.residual.parameters()]

    def train(self, mode: bool = True) -> ResidualAdapter:
        super().train(mode)
        self.base.eval()
        return self

    def _inputs(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.gain + self.shift

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self._inputs(x)
        y = self.base(x)
        return y + self.residual(torch.cat([x[:, -1], y], dim=1))

    def mean_and_variance(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The adapted prediction and the base's variance at the adapted inputs, in one pass
        over the inputs' affine map."""
        return self.forward(x), self.variance(x)

    def variance(self, x: torch.Tensor) -> torch.Tensor:
        """The base's predictive variance at the adapted inputs (standardised units)."""
        return self.base.variance(self._inputs(x))
