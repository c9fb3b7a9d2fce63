"""KL divergence between Gaussians fitted to the two robots' latent batches.

Each batch is summarised by its mean and its sample covariance (denominator n − 1) plus
``ridge``·I, which keeps the covariance positive definite when the batch is smaller than the
latent size or the latents collapse onto a subspace. The divergence is then the closed form

    KL(P ‖ Q) = ½ [tr(Σ_Q⁻¹ Σ_P) + (μ_Q − μ_P)ᵀ Σ_Q⁻¹ (μ_Q − μ_P) − d + ln det Σ_Q − ln det Σ_P],

computed through Cholesky factors, and differentiable in both batches.
"""

from __future__ import annotations

from typing import Literal

import torch
from pydantic import Field

from dadyn.models.aligner import Aligner
from dadyn.plugin import PluginConfig
from dadyn.stats import fit_gaussian, gaussian_kl


class KlConfig(PluginConfig):
    """Covariance regularisation and direction of the KL aligner."""

    ridge: float = Field(
        default=1e-3, gt=0, description="added to each covariance's diagonal (ridge·I)"
    )
    direction: Literal["symmetric", "source_to_target", "target_to_source"] = Field(
        default="symmetric",
        description="½[KL(S‖T) + KL(T‖S)], or one direction only: KL(S‖T) or KL(T‖S)",
    )


class KlAligner(Aligner):
    """KL divergence between Gaussians fitted to the source and target latent batches.

    Zero only when both batches have the same mean and covariance; unlike MMD it sees only
    the first two moments, and it is invariant to any invertible affine map of the latents
    applied to both robots alike (up to the ridge). ``stats`` holds both directions.
    """

    name = "kl"
    Config = KlConfig
    config: KlConfig

    def forward(
        self, z_source: torch.Tensor, z_target: torch.Tensor, *, progress: float = 0.0
    ) -> torch.Tensor:
        self.check_batches(z_source, z_target)
        ridge = self.config.ridge
        mean_s, cov_s = fit_gaussian(z_source, ridge)
        mean_t, cov_t = fit_gaussian(z_target, ridge)
        direction = self.config.direction
        if direction == "source_to_target":
            loss = gaussian_kl(mean_s, cov_s, mean_t, cov_t)
            self.stats = {"kl_st": loss.item()}
            return loss
        if direction == "target_to_source":
            loss = gaussian_kl(mean_t, cov_t, mean_s, cov_s)
            self.stats = {"kl_ts": loss.item()}
            return loss
        kl_st = gaussian_kl(mean_s, cov_s, mean_t, cov_t)
        kl_ts = gaussian_kl(mean_t, cov_t, mean_s, cov_s)
        self.stats = {"kl_st": kl_st.item(), "kl_ts": kl_ts.item()}
        return 0.5 * (kl_st + kl_ts)
