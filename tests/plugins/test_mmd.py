"""MMD against a direct double loop, and the behaviour every aligner must show."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import torch

from dadyn.stats import median_bandwidth, mmd2
from dadyn_aligners.mmd import MmdAligner, MmdConfig


def mmd2_loop(x: np.ndarray, y: np.ndarray, sigma: float, unbiased: bool) -> float:
    """MMD² by the textbook double sums, with k(a, b) = exp(−‖a − b‖² / (2σ²))."""

    def k(a: np.ndarray, b: np.ndarray) -> float:
        return math.exp(-float(np.sum((a - b) ** 2)) / (2 * sigma**2))

    m, n = len(x), len(y)
    sxx = sum(k(x[i], x[j]) for i in range(m) for j in range(m) if not (unbiased and i == j))
    syy = sum(k(y[i], y[j]) for i in range(n) for j in range(n) if not (unbiased and i == j))
    sxy = sum(k(x[i], y[j]) for i in range(m) for j in range(n))
    dx = m * (m - 1) if unbiased else m * m
    dy = n * (n - 1) if unbiased else n * n
    return sxx / dx + syy / dy - 2 * sxy / (m * n)


@pytest.mark.parametrize("sigma", [0.3, 1.0, 2.5])
@pytest.mark.parametrize("unbiased", [False, True])
def test_matches_double_loop(sigma: float, unbiased: bool) -> None:
    rng = np.random.default_rng(1)
    x = rng.normal(size=(17, 4))
    y = rng.normal(0.4, 1.3, size=(11, 4))
    got = mmd2(torch.tensor(x), torch.tensor(y), [sigma], unbiased=unbiased).item()
    assert got == pytest.approx(mmd2_loop(x, y, sigma, unbiased), rel=1e-10, abs=1e-12)


def test_multi_bandwidth_is_the_average() -> None:
    rng = np.random.default_rng(2)
    x, y = rng.normal(size=(9, 3)), rng.normal(1, 1, size=(12, 3))
    got = mmd2(torch.tensor(x), torch.tensor(y), [0.5, 2.0]).item()
    want = (mmd2_loop(x, y, 0.5, False) + mmd2_loop(x, y, 2.0, False)) / 2
    assert got == pytest.approx(want, rel=1e-10)


@pytest.mark.parametrize(("m", "n"), [(10, 7), (3, 3), (1, 2)])
def test_median_heuristic_matches_numpy(m: int, n: int) -> None:
    rng = np.random.default_rng(3)
    x, y = rng.normal(size=(m, 3)), rng.normal(size=(n, 3))
    z = np.concatenate([x, y])
    d = np.sqrt(((z[:, None] - z[None]) ** 2).sum(-1))
    off = d[~np.eye(len(z), dtype=bool)]
    want = float(np.median(off))
    assert median_bandwidth(torch.tensor(x), torch.tensor(y)) == pytest.approx(want, rel=1e-6)


def test_aligner_is_mmd2_at_the_median_bandwidth() -> None:
    g = torch.Generator().manual_seed(4)
    x, y = torch.randn(30, 5, generator=g), torch.randn(20, 5, generator=g) + 0.3
    sigma = median_bandwidth(x, y)
    for estimator in ("biased", "unbiased"):
        aligner = MmdAligner(MmdConfig(estimator=estimator), latent_dim=5)
        got = aligner(x, y).item()
        want = mmd2_loop(x.double().numpy(), y.double().numpy(), sigma, estimator == "unbiased")
        assert got == pytest.approx(want, rel=1e-4, abs=1e-7)
        assert aligner.stats["sigma"] == pytest.approx(sigma, rel=1e-12)


def test_near_zero_on_one_distribution_and_grows_with_shift() -> None:
    g = torch.Generator().manual_seed(0)
    aligner = MmdAligner(
        MmdConfig(bandwidth="fixed", sigma=1.0, estimator="unbiased"), latent_dim=8
    )
    a = torch.randn(400, 8, generator=g)
    b = torch.randn(400, 8, generator=g)
    same = aligner(a, b).item()
    values = [aligner(a, b + shift).item() for shift in (0.25, 0.5, 1.0, 2.0)]
    assert abs(same) < 0.01
    assert all(v2 > v1 for v1, v2 in zip([same, *values], values, strict=False))
    assert values[-1] > 50 * abs(same)


def test_gradient_reaches_the_inputs() -> None:
    g = torch.Generator().manual_seed(0)
    x = torch.randn(64, 4, generator=g, requires_grad=True)
    y = torch.randn(64, 4, generator=g) + 1.0
    for bandwidth in ("median", "fixed", "multi"):
        x.grad = None
        MmdAligner(MmdConfig(bandwidth=bandwidth), latent_dim=4)(x, y).backward()
        assert x.grad is not None and x.grad.abs().sum().item() > 0


def test_sigma_is_logged() -> None:
    aligner = MmdAligner(MmdConfig(bandwidth="fixed", sigma=0.7), latent_dim=2)
    aligner(torch.randn(5, 2), torch.randn(5, 2))
    assert aligner.stats == {"sigma": 0.7}


def test_bad_input() -> None:
    with pytest.raises(ValueError, match=re.escape("got (4, 3) and (4, 2)")):
        mmd2(torch.zeros(4, 3), torch.zeros(4, 2), [1.0])
    with pytest.raises(ValueError, match="at least 2 samples"):
        mmd2(torch.zeros(1, 3), torch.zeros(4, 3), [1.0], unbiased=True)
    with pytest.raises(ValueError, match="sigmas must be a non-empty list"):
        MmdConfig(sigmas=(1.0, -1.0))
