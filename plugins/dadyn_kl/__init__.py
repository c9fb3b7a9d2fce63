"""The ``kl`` aligner: closed-form KL divergence between Gaussians fitted to each robot's batch."""

from dadyn_kl.kl import KlAligner, KlConfig, fit_gaussian, gaussian_kl

__all__ = ["KlAligner", "KlConfig", "fit_gaussian", "gaussian_kl"]
