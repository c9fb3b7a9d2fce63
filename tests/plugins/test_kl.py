"""The KL aligner against a numpy closed form and a scipy Monte-Carlo estimate."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from pydantic import ValidationError
from scipy import stats

from dadyn import registry as reg
from dadyn.stats import fit_gaussian, gaussian_kl
from dadyn_aligners.kl import KlAligner, KlConfig


def kl_numpy(mp: np.ndarray, cp: np.ndarray, mq: np.ndarray, cq: np.ndarray) -> float:
    """KL(N(mp, cp) ‖ N(mq, cq)) by the textbook formula with explicit inverses."""
    d = len(mp)
    iq = np.linalg.inv(cq)
    diff = mq - mp
    _, ldp = np.linalg.slogdet(cp)
    _, ldq = np.linalg.slogdet(cq)
    return 0.5 * (np.trace(iq @ cp) + diff @ iq @ diff - d + ldq - ldp)


def _batches(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    mix = rng.normal(size=(5, 5))
    x = rng.normal(size=(60, 5)) @ mix
    y = rng.normal(0.7, 1.4, size=(45, 5)) @ (mix + 0.3 * rng.normal(size=(5, 5)))
    return x, y


@pytest.mark.parametrize("ridge", [1e-3, 0.5])
def test_matches_numpy_on_np_cov(ridge: float) -> None:
    x, y = _batches()
    mx, cx = x.mean(0), np.cov(x, rowvar=False) + ridge * np.eye(5)
    my, cy = y.mean(0), np.cov(y, rowvar=False) + ridge * np.eye(5)
    st, ts = kl_numpy(mx, cx, my, cy), kl_numpy(my, cy, mx, cx)
    tx, ty = torch.tensor(x), torch.tensor(y)
    cases = {"symmetric": 0.5 * (st + ts), "source_to_target": st, "target_to_source": ts}
    for direction, want in cases.items():
        got = KlAligner(KlConfig(ridge=ridge, direction=direction), latent_dim=5)(tx, ty).item()
        assert got == pytest.approx(want, rel=1e-9)
    assert st != pytest.approx(ts, rel=1e-3)


def test_fitted_gaussian_is_mean_and_ridged_sample_covariance() -> None:
    x, _ = _batches(1)
    mean, cov = fit_gaussian(torch.tensor(x), 0.25)
    np.testing.assert_allclose(mean.numpy(), x.mean(0), rtol=1e-12)
    np.testing.assert_allclose(cov.numpy(), np.cov(x, rowvar=False) + 0.25 * np.eye(5), rtol=1e-10)


def test_closed_form_matches_scipy_monte_carlo() -> None:
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    mp, cp = np.array([0.0, 1.0, -0.5]), a @ a.T + 0.5 * np.eye(3)
    mq, cq = np.array([0.5, 0.0, 0.5]), b @ b.T + 0.5 * np.eye(3)
    p, q = stats.multivariate_normal(mp, cp), stats.multivariate_normal(mq, cq)
    s = p.rvs(size=400_000, random_state=3)
    monte_carlo = float(np.mean(p.logpdf(s) - q.logpdf(s)))
    closed = gaussian_kl(*(torch.tensor(v) for v in (mp, cp, mq, cq))).item()
    assert closed == pytest.approx(monte_carlo, rel=0.02)
    assert closed == pytest.approx(kl_numpy(mp, cp, mq, cq), rel=1e-10)


def test_zero_for_identical_batches_and_grows_with_shift() -> None:
    g = torch.Generator().manual_seed(0)
    a, b = torch.randn(500, 6, generator=g), torch.randn(500, 6, generator=g)
    kl = KlAligner(latent_dim=6)
    assert kl(a, a.clone()).item() == pytest.approx(0.0, abs=1e-10)
    values = [kl(a, b + s).item() for s in (0.0, 0.5, 1.0, 2.0)]
    assert values[0] < 0.05
    assert values == sorted(values) and values[-1] > 100 * values[0]
    assert values[-1] == pytest.approx(6 * 2.0**2 / 2, rel=0.1)


def test_gradient_reaches_both_batches() -> None:
    g = torch.Generator().manual_seed(1)
    x = torch.randn(64, 4, generator=g, requires_grad=True)
    y = (torch.randn(64, 4, generator=g) * 2 + 1).requires_grad_()
    KlAligner(latent_dim=4)(x, y).backward()
    assert x.grad.abs().sum() > 0 and y.grad.abs().sum() > 0


def test_ridge_keeps_a_rank_deficient_batch_finite() -> None:
    g = torch.Generator().manual_seed(2)
    x = torch.randn(4, 16, generator=g)
    y = torch.randn(4, 16, generator=g)
    assert torch.isfinite(KlAligner(latent_dim=16)(x, y))


def test_bad_inputs_and_config() -> None:
    with pytest.raises(ValueError, match="at least 2 samples, got 1"):
        KlAligner(latent_dim=3)(torch.zeros(1, 3), torch.zeros(5, 3))
    with pytest.raises(ValueError, match=r"\(n, 3\) batches, got \(5, 3\) and \(5, 2\)"):
        KlAligner(latent_dim=3)(torch.zeros(5, 3), torch.zeros(5, 2))
    with pytest.raises(ValidationError, match="greater than 0"):
        KlConfig(ridge=0)
    with pytest.raises(ValidationError):
        KlConfig(direction="forward")


def test_registered_through_its_entry_point() -> None:
    info = next(i for i in reg.aligners.infos() if i.name == "kl")
    assert (info.target, info.source) == ("dadyn_aligners.kl:KlAligner", "entry-point")
    kl = reg.aligners.create("kl", {"ridge": 0.01, "direction": "source_to_target"}, latent_dim=4)
    assert isinstance(kl, KlAligner) and kl.config.ridge == 0.01
