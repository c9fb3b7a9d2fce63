"""The ``none`` aligner: no alignment term, for the ablation against every other aligner."""

from __future__ import annotations

from typing import ClassVar

import torch

from dadyn.models.aligner import Aligner
from dadyn.plugin import PluginConfig


class NoAlignConfig(PluginConfig):
    """The ``none`` aligner has no parameters."""


class NoAligner(Aligner):
    """Always 0: training optimises reconstruction and dynamics only.

    The zero is ``0 · (Σ z_S + Σ z_T)`` rather than a constant, so that it is a node of the
    batch's graph (with the inputs' dtype and device) and ``backward()`` through the total
    loss behaves as for any other aligner. ``aligns = False`` tells the conformance checks
    not to expect it to grow with a shift or to send a gradient.
    """

    name = "none"
    Config = NoAlignConfig
    config: NoAlignConfig
    aligns: ClassVar[bool] = False

    def forward(
        self, z_source: torch.Tensor, z_target: torch.Tensor, *, progress: float = 0.0
    ) -> torch.Tensor:
        self.check_batches(z_source, z_target)
        return 0.0 * (z_source.sum() + z_target.sum())
