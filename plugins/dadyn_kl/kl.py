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


def fit_gaussian(z: torch.Tensor, ridge: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean (D,) and ridge-regularised sample covariance (D × D) of a batch ``z`` (n × D)."""
    if z.ndim != 2:
        raise ValueError(f"expected an (n, D) batch, got shape {tuple(z.shape)}")
    n, d = z.shape
    if n < 2:
        raise ValueError(f"fitting a Gaussian needs at least 2 samples, got {n}")
    mean = z.mean(dim=0)
    centred = z - mean
    cov = centred.T @ centred / (n - 1)
    return mean, cov + ridge * torch.eye(d, dtype=z.dtype, device=z.device)


def gaussian_kl(
    mean_p: torch.Tensor, cov_p: torch.Tensor, mean_q: torch.Tensor, cov_q: torch.Tensor
) -> torch.Tensor:
    """KL(N(mean_p, cov_p) ‖ N(mean_q, cov_q)) in nats; both covariances positive definite."""
    d = mean_p.shape[0]
    chol_p = torch.linalg.cholesky(cov_p)
    chol_q = torch.linalg.cholesky(cov_q)
    diff = (mean_q - mean_p).unsqueeze(1)
    trace = torch.cholesky_solve(cov_p, chol_q).diagonal().sum()
    maha = (diff * torch.cholesky_solve(diff, chol_q)).sum()
    logdet_p = 2.0 * chol_p.diagonal().log().sum()
    logdet_q = 2.0 * chol_q.diagonal().log().sum()
    return 0.5 * (trace + maha - d + logdet_q - logdet_p)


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

    def __init__(self, config: KlConfig | None = None, *, latent_dim: int | None = None) -> None:
        super().__init__(latent_dim=latent_dim)
        self.config = config if config is not None else KlConfig()

    def forward(
        self, z_source: torch.Tensor, z_target: torch.Tensor, *, progress: float = 0.0
    ) -> torch.Tensor:
        if z_source.ndim != 2 or z_target.ndim != 2 or z_source.shape[1] != z_target.shape[1]:
            raise ValueError(
                "the kl aligner needs two (n, D) batches of one D, got "
                f"{tuple(z_source.shape)} and {tuple(z_target.shape)}"
            )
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
