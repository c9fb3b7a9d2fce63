"""Domain-adversarial alignment (DANN, Ganin et al. 2016) of the robots' latents.

A discriminator ``D(z)`` (one logit: source vs target) is trained with a binary cross-entropy
on logits. Its input passes through a gradient reversal layer: the forward pass is the
identity, the backward pass multiplies the gradient by −λ, so one ``backward()`` of the
trainer's total loss trains the discriminator to tell the robots apart and the encoder to
stop it. λ rises from 0 to ≈ 1 with training progress p ∈ [0, 1] as
λ = 2 / (1 + exp(−γ p)) − 1 (γ = 10), unless a fixed λ is configured.

The loss the trainer sees is the discriminator's BCE, which is ≈ ln 2 when the robots cannot
be told apart and falls as they separate. :meth:`DannAligner.divergence` turns it into a
divergence (ln 2 − BCE: ≈ 0 for one distribution, growing with a shift, at most ln 2).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch
from pydantic import Field, PositiveInt
from torch import nn
from torch.nn import functional as F

from dadyn.models.aligner import Aligner
from dadyn.plugin import PluginConfig
from dadyn.stats import domain_accuracy


class GradientReversal(torch.autograd.Function):
    """Identity forward; the gradient times −λ backward."""

    @staticmethod
    def forward(ctx: Any, x: torch.Tensor, lam: float) -> torch.Tensor:
        ctx.lam = lam
        return x.view_as(x)

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> tuple[torch.Tensor, None]:
        return -ctx.lam * grad, None


def grad_reverse(x: torch.Tensor, lam: float) -> torch.Tensor:
    """``x`` unchanged, with its gradient reversed and scaled by ``lam`` on the way back."""
    return GradientReversal.apply(x, lam)


def scheduled_lambda(progress: float, gamma: float = 10.0) -> float:
    """Ganin's schedule λ(p) = 2 / (1 + exp(−γ p)) − 1: 0 at p = 0, → 1 as p → 1."""
    if not 0.0 <= progress <= 1.0:
        raise ValueError(f"training progress must lie in [0, 1], got {progress}")
    return 2.0 / (1.0 + math.exp(-gamma * progress)) - 1.0


class Discriminator(nn.Module):
    """An MLP from a latent (… × D) to one domain logit (…,): > 0 means "source"."""

    def __init__(self, latent_dim: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = latent_dim
        for h in hidden:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        layers.append(nn.Linear(width, 1))
        self.net = nn.Sequential(*layers)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return self.net(z).squeeze(-1)


class DannConfig(PluginConfig):
    """Discriminator size and the reversal-strength schedule."""

    hidden: tuple[PositiveInt, ...] = Field(
        default=(64,),
        description="hidden layer widths of the discriminator MLP (empty: a linear one)",
    )
    grl_lambda: float | None = Field(
        default=None,
        ge=0,
        description="fixed reversal strength λ; None follows λ = 2/(1+exp(−γp)) − 1",
    )
    gamma: float = Field(default=10.0, gt=0, description="steepness γ of the λ schedule")


class DannAligner(Aligner):
    """Adversarial alignment through a gradient reversal layer and a domain discriminator.

    Build it with ``from_config(config, latent_dim=D)``: the discriminator's parameters
    exist from construction, so the trainer's optimiser (built before the first batch)
    holds them. ``stats`` holds the last batch's ``bce``, ``accuracy`` and ``lambda``.
    """

    name = "dann"
    Config = DannConfig
    config: DannConfig

    def __init__(self, config: DannConfig | None = None, *, latent_dim: int) -> None:
        super().__init__(config, latent_dim=latent_dim)
        self.discriminator = Discriminator(latent_dim, self.config.hidden)

    def reversal_strength(self, progress: float) -> float:
        """λ at training progress ``progress`` ∈ [0, 1]."""
        if not 0.0 <= progress <= 1.0:
            raise ValueError(f"training progress must lie in [0, 1], got {progress}")
        if self.config.grl_lambda is not None:
            return self.config.grl_lambda
        return scheduled_lambda(progress, self.config.gamma)

    def domain_loss(self, z_source: torch.Tensor, z_target: torch.Tensor) -> torch.Tensor:
        """The discriminator's BCE on logits (source = 1, target = 0), without reversal.

        Each robot's mean BCE counts half, so unequal batch sizes do not bias the
        discriminator towards the larger robot.
        """
        self.check_batches(z_source, z_target)
        logit_s = self.discriminator(z_source)
        logit_t = self.discriminator(z_target)
        bce_s = F.binary_cross_entropy_with_logits(logit_s, torch.ones_like(logit_s))
        bce_t = F.binary_cross_entropy_with_logits(logit_t, torch.zeros_like(logit_t))
        loss = 0.5 * (bce_s + bce_t)
        with torch.no_grad():
            acc = 0.5 * ((logit_s > 0).float().mean() + (logit_t <= 0).float().mean())
        self.stats = {"bce": loss.item(), "accuracy": acc.item()}
        return loss

    def divergence(self, z_source: torch.Tensor, z_target: torch.Tensor) -> torch.Tensor:
        """ln 2 − BCE: ≈ 0 when the discriminator cannot tell the robots apart.

        With an optimal discriminator this is the Jensen–Shannon divergence (nats); it is a
        lower bound of it for any other, and may dip below 0 for a poor one.
        """
        return math.log(2.0) - self.domain_loss(z_source, z_target)

    def measure_name(self) -> str:
        return "domain accuracy (logistic regression, 2-fold CV)"

    def measure(self, z_source: np.ndarray, z_target: np.ndarray, *, seed: int = 0) -> float:
        """Balanced accuracy of a freshly trained domain classifier: this aligner's own
        discriminator is untrained when built from its config, so it cannot measure."""
        return domain_accuracy(z_source, z_target, seed=seed)

    def forward(
        self, z_source: torch.Tensor, z_target: torch.Tensor, *, progress: float = 0.0
    ) -> torch.Tensor:
        lam = self.reversal_strength(progress)
        loss = self.domain_loss(grad_reverse(z_source, lam), grad_reverse(z_target, lam))
        self.stats["lambda"] = lam
        return loss
