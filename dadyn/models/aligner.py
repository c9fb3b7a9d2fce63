"""The Aligner interface: a divergence between the two robots' latent batches."""

from __future__ import annotations

from abc import abstractmethod

import torch
from torch import nn

from dadyn.plugin import Plugin


class Aligner(Plugin, nn.Module):
    """A differentiable loss that is ≈ 0 when the robots' latents share one distribution.

    Aligners that own parameters (e.g. a domain discriminator) take ``latent_dim=D`` in their
    constructor (or ``from_config``) and size them before the optimiser is made; the experiment
    passes it wherever the signature accepts it (:func:`dadyn.plugin.build_kwargs`). The
    trainer optimises an aligner's parameters in their own group, at ``lr × lr_scale`` (class
    or instance attribute, default 1). ``stats`` holds the last call's diagnostics (e.g. the
    kernel bandwidth).
    """

    lr_scale: float = 1.0

    def __init__(self) -> None:
        nn.Module.__init__(self)
        self.stats: dict[str, float] = {}

    @abstractmethod
    def forward(
        self, z_source: torch.Tensor, z_target: torch.Tensor, *, progress: float = 0.0
    ) -> torch.Tensor:
        """The alignment loss (a scalar) between ``z_source`` (m × D) and ``z_target`` (n × D).

        ``progress`` ∈ [0, 1] is the fraction of training done, for scheduled aligners.
        """
