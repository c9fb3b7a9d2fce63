"""The ``dann`` aligner: a domain discriminator trained through a gradient reversal layer."""

from dadyn_dann.dann import (
    DannAligner,
    DannConfig,
    Discriminator,
    GradientReversal,
    grad_reverse,
    scheduled_lambda,
)

__all__ = [
    "DannAligner",
    "DannConfig",
    "Discriminator",
    "GradientReversal",
    "grad_reverse",
    "scheduled_lambda",
]
