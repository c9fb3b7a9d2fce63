"""The built-in aligners, registered through entry points exactly as a third party's are.

``mmd`` (the paper's RBF-kernel MMD²), ``coral`` (covariance distance), ``kl`` (Gaussian KL),
``dann`` (domain-adversarial, gradient reversal) and ``none`` (the ablation). Their shared
statistics live in :mod:`dadyn.stats`; the core package never imports this one.
"""

from dadyn_aligners.coral import CoralAligner, CoralConfig, coral_loss
from dadyn_aligners.dann import (
    DannAligner,
    DannConfig,
    Discriminator,
    GradientReversal,
    grad_reverse,
    scheduled_lambda,
)
from dadyn_aligners.kl import KlAligner, KlConfig
from dadyn_aligners.mmd import MmdAligner, MmdConfig
from dadyn_aligners.none import NoAlignConfig, NoAligner

__all__ = [
    "CoralAligner",
    "CoralConfig",
    "DannAligner",
    "DannConfig",
    "Discriminator",
    "GradientReversal",
    "KlAligner",
    "KlConfig",
    "MmdAligner",
    "MmdConfig",
    "NoAlignConfig",
    "NoAligner",
    "coral_loss",
    "grad_reverse",
    "scheduled_lambda",
]
