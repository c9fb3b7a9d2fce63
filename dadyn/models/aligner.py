"""The Aligner interface: a divergence between the two robots' latent batches."""

from __future__ import annotations

from abc import abstractmethod
from typing import Any, ClassVar, Self

import numpy as np
import torch
from torch import nn

from dadyn.plugin import Plugin, PluginConfig


class Aligner(Plugin, nn.Module):
    """A differentiable loss that is ≈ 0 when the robots' latents share one distribution.

    What the trainer, ``dadyn compare`` and the conformance checks rely on, all declared here:

    - the constructor is ``(config=None, *, latent_dim: int)`` and keeps ``config`` (the
      defaults when ``None``) as ``self.config``; ``latent_dim=D`` is the encoder's latent
      size, always passed (by the registry's ``create(..., latent_dim=D)``), so that an
      aligner owning parameters, e.g. a domain discriminator, can size them before the
      optimiser is made;
    - ``forward(z_source, z_target, progress=...)`` returns the scalar loss; it starts with
      :meth:`check_batches`, the one input check;
    - ``stats`` holds the last call's diagnostics (e.g. the kernel bandwidth), logged by the
      trainer; empty until the first call;
    - ``lr_scale``: the trainer optimises the aligner's own parameters at ``lr × lr_scale``;
    - ``aligns``: False for an aligner that deliberately aligns nothing (the ``none``
      ablation), which must then return exactly 0, attached to the graph;
    - :meth:`divergence`: a differentiable divergence that is ≈ 0 for one distribution and
      grows with a shift (the loss itself by default; an adversarial aligner overrides it);
    - :meth:`measure`: the aligner's divergence between two *fixed* sets of latents (e.g. the
      test latents of trained runs), and :meth:`measure_name`, for comparisons.
    """

    lr_scale: ClassVar[float] = 1.0
    aligns: ClassVar[bool] = True

    config: PluginConfig

    def __init__(self, config: PluginConfig | None = None, *, latent_dim: int) -> None:
        nn.Module.__init__(self)
        if isinstance(latent_dim, bool) or not isinstance(latent_dim, int) or latent_dim <= 0:
            raise ValueError(
                f"the {self.name} aligner needs latent_dim, a positive integer (the encoder's "
                f"latent size), got {latent_dim!r}"
            )
        self.config = config if config is not None else self.Config()
        self.latent_dim = latent_dim
        self.stats: dict[str, float] = {}

    @classmethod
    def from_config(
        cls, config: PluginConfig | None = None, *, latent_dim: int | None = None, **kwargs: Any
    ) -> Self:
        """Build the aligner from a validated config for latents of size ``latent_dim``."""
        if latent_dim is None:
            raise ValueError(
                f"the {cls.name} aligner needs the encoder's latent size: build it with "
                "from_config(config, latent_dim=encoder.latent_dim)"
            )
        return super().from_config(config, latent_dim=latent_dim, **kwargs)

    def check_batches(self, z_source: torch.Tensor, z_target: torch.Tensor) -> None:
        """Refuse anything but two (n, D) batches of this aligner's D, each non-empty."""
        d = self.latent_dim
        if (
            z_source.ndim != 2
            or z_target.ndim != 2
            or z_source.shape[1] != d
            or z_target.shape[1] != d
            or z_source.shape[0] == 0
            or z_target.shape[0] == 0
        ):
            raise ValueError(
                f"the {self.name} aligner needs two non-empty (n, {d}) batches, got "
                f"{tuple(z_source.shape)} and {tuple(z_target.shape)}"
            )

    @abstractmethod
    def forward(
        self, z_source: torch.Tensor, z_target: torch.Tensor, *, progress: float = 0.0
    ) -> torch.Tensor:
        """The alignment loss (a scalar) between ``z_source`` (m × D) and ``z_target`` (n × D).

        ``progress`` ∈ [0, 1] is the fraction of training done, for scheduled aligners.
        """

    def divergence(self, z_source: torch.Tensor, z_target: torch.Tensor) -> torch.Tensor:
        """A differentiable divergence between the batches: the loss at the end of training."""
        return self(z_source, z_target, progress=1.0)

    def measure_name(self) -> str:
        """What :meth:`measure` reports, for tables."""
        return f"{self.name} loss"

    def measure(self, z_source: np.ndarray, z_target: np.ndarray, *, seed: int = 0) -> float:
        """The divergence between two fixed latent sets (float64, no gradient).

        The aligner is converted to float64 and put in eval mode, so build one for measuring.

        ``seed`` fixes any randomness of the measurement (used by aligners whose measure
        fits something, such as a domain classifier).
        """
        self.double().eval()
        with torch.no_grad():
            value = self.divergence(torch.from_numpy(z_source), torch.from_numpy(z_target))
        return float(value)
