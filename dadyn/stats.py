"""Statistics of two robots' latent sets shared by the aligners, the reports and ``compare``.

Torch functions take batches (n × D) and stay differentiable, so the aligners' losses are
built from them; :func:`domain_accuracy` works on fixed numpy latents.
"""

from __future__ import annotations

import functools

import numpy as np
import torch


def check_pair(x: torch.Tensor, y: torch.Tensor, what: str) -> None:
    """Refuse anything but two (n, D) batches of one D, naming ``what`` needs them."""
    if x.ndim != 2 or y.ndim != 2 or x.shape[1] != y.shape[1]:
        raise ValueError(
            f"{what} needs two (n, D) batches of one D, got {tuple(x.shape)} and {tuple(y.shape)}"
        )


def squared_distances(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Pairwise squared Euclidean distances ‖x_i − y_j‖² (m × n), differentiable everywhere."""
    xx = (x * x).sum(dim=1, keepdim=True)
    yy = (y * y).sum(dim=1, keepdim=True)
    return (xx + yy.T - 2.0 * x @ y.T).clamp_min(0.0)


def pooled_distances(x: torch.Tensor, y: torch.Tensor, *, unbiased: bool = False) -> torch.Tensor:
    """Squared distances (N × N) of the pooled sample ``[x; y]``, after checking the batches
    (the unbiased MMD estimate needs two samples per domain)."""
    check_pair(x, y, "mmd2")
    if unbiased and (x.shape[0] < 2 or y.shape[0] < 2):
        raise ValueError("the unbiased MMD estimate needs at least 2 samples per domain")
    z = torch.cat([x, y])
    return squared_distances(z, z)


@functools.lru_cache(maxsize=8)
def _distinct_pairs(n: int) -> torch.Tensor:
    """Flat indices ``i·n + j`` of the pairs i < j of an (n × n) matrix."""
    i, j = torch.triu_indices(n, n, offset=1)
    return i * n + j


def pooled_median(d2: torch.Tensor) -> float:
    """Median heuristic from the pooled sample's squared distances ``d2`` (N × N): the median
    Euclidean distance over the distinct pairs (i < j); for an even count, the mean of the two
    middle values, as numpy's median. 1 when there is no pair or the median is 0.

    Found by one partial sort of the squared distances (the square root keeps their order).
    """
    n = d2.shape[0]
    pairs = d2.detach().reshape(-1)[_distinct_pairs(n).to(d2.device)].double().cpu().numpy()
    m = pairs.size
    if m == 0:
        return 1.0
    mid = [(m - 1) // 2, m // 2]
    sigma = float(np.sqrt(np.partition(pairs, mid)[mid]).mean())
    return sigma if sigma > 0 else 1.0


def median_bandwidth(x: torch.Tensor, y: torch.Tensor) -> float:
    """Median heuristic: σ = median pairwise Euclidean distance of the pooled sample
    (see :func:`pooled_median`), computed without gradient."""
    with torch.no_grad():
        z = torch.cat([x, y]).detach()
        return pooled_median(squared_distances(z, z))


def pooled_mmd2(
    d2: torch.Tensor, m: int, sigmas: list[float] | tuple[float, ...], *, unbiased: bool = False
) -> torch.Tensor:
    """Squared MMD from the squared distances ``d2`` (N × N) of the pooled sample whose first
    ``m`` rows are one domain and the rest the other (see :func:`mmd2`).

    Each kernel matrix is reduced to its four block sums by one product with the (N × 2)
    domain indicator, so no block is sliced or copied.
    """
    n = d2.shape[0] - m
    member = d2.new_zeros(d2.shape[0], 2)
    member[:m, 0] = 1.0
    member[m:, 1] = 1.0
    within = (m * (m - 1), n * (n - 1)) if unbiased else (m * m, n * n)
    total = d2.new_zeros(())
    for sigma in sigmas:
        k = (d2 * (-1.0 / (2.0 * sigma * sigma))).exp()
        block = member.T @ (k @ member)
        sxx, syy, sxy = block[0, 0], block[1, 1], block[0, 1] + block[1, 0]
        if unbiased:
            diag = k.diagonal()
            sxx, syy = sxx - diag[:m].sum(), syy - diag[m:].sum()
        total = total + sxx / within[0] + syy / within[1] - sxy / (m * n)
    return total / len(sigmas)


def mmd2(
    x: torch.Tensor,
    y: torch.Tensor,
    sigmas: list[float] | tuple[float, ...],
    *,
    unbiased: bool = False,
) -> torch.Tensor:
    """Squared MMD between samples ``x`` (m × D) and ``y`` (n × D).

    The kernel is ``k(a, b) = exp(−‖a − b‖² / (2σ²))`` on the squared Euclidean distance,
    averaged over ``sigmas``. The biased estimate is the V-statistic (all pairs, diagonal
    included); the unbiased one leaves the within-sample diagonals out.
    """
    d2 = pooled_distances(x, y, unbiased=unbiased)
    return pooled_mmd2(d2, x.shape[0], sigmas, unbiased=unbiased)


def covariance(z: torch.Tensor, mean: torch.Tensor | None = None) -> torch.Tensor:
    """Sample covariance (D × D, denominator n − 1) of a batch ``z`` (n × D), about ``mean``
    (the batch mean, computed here when not given)."""
    if z.ndim != 2:
        raise ValueError(f"a covariance needs an (n, D) batch, got shape {tuple(z.shape)}")
    n = z.shape[0]
    if n < 2:
        raise ValueError(f"a covariance needs at least 2 samples, got {n}")
    centred = z - (z.mean(dim=0) if mean is None else mean)
    return centred.T @ centred / (n - 1)


def fit_gaussian(z: torch.Tensor, ridge: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean (D,) and ridge-regularised sample covariance (D × D) of a batch ``z`` (n × D)."""
    mean = z.mean(dim=0)
    cov = covariance(z, mean)
    return mean, cov + ridge * torch.eye(z.shape[1], dtype=z.dtype, device=z.device)


def gaussian_kl(
    mean_p: torch.Tensor, cov_p: torch.Tensor, mean_q: torch.Tensor, cov_q: torch.Tensor
) -> torch.Tensor:
    """KL(N(mean_p, cov_p) ‖ N(mean_q, cov_q)) in nats; both covariances positive definite.

    Computed through Cholesky factors: the trace and Mahalanobis terms by triangular solves,
    the log-determinants from the factors' diagonals.
    """
    d = mean_p.shape[0]
    chol_p = torch.linalg.cholesky(cov_p)
    chol_q = torch.linalg.cholesky(cov_q)
    diff = (mean_q - mean_p).unsqueeze(1)
    trace = torch.cholesky_solve(cov_p, chol_q).diagonal().sum()
    maha = (diff * torch.cholesky_solve(diff, chol_q)).sum()
    logdet_p = 2.0 * chol_p.diagonal().log().sum()
    logdet_q = 2.0 * chol_q.diagonal().log().sum()
    return 0.5 * (trace + maha - d + logdet_q - logdet_p)


def domain_accuracy(z_source: np.ndarray, z_target: np.ndarray, *, seed: int) -> float:
    """Balanced accuracy of a logistic-regression domain classifier (standardised latents,
    2-fold stratified cross-validation): 0.5 when the robots cannot be told apart."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import StratifiedKFold, cross_val_score
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    z = np.concatenate([z_source, z_target])
    y = np.concatenate([np.ones(len(z_source)), np.zeros(len(z_target))])
    clf = make_pipeline(StandardScaler(), LogisticRegression(max_iter=1000))
    folds = StratifiedKFold(n_splits=2, shuffle=True, random_state=seed)
    return float(cross_val_score(clf, z, y, cv=folds, scoring="balanced_accuracy").mean())
