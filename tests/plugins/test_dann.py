"""DANN: the reversal layer, the discriminator's training, the λ schedule and its progress."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from pydantic import ValidationError

from dadyn import registry as reg
from dadyn.models.cnn import CnnConfig, CnnEncoder
from dadyn.train import TrainConfig, train_autoencoder
from dadyn_aligners.dann import DannAligner, DannConfig, grad_reverse, scheduled_lambda
from tests.autoencoders import autoencoder_for


def _pair(n: int = 256, d: int = 4, shift: float = 3.0, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    return torch.randn(n, d, generator=g), torch.randn(n, d, generator=g) + shift


def test_schedule_values() -> None:
    assert scheduled_lambda(0.0) == 0.0
    assert scheduled_lambda(0.5) == pytest.approx(2 / (1 + math.exp(-5)) - 1, rel=1e-12)
    assert scheduled_lambda(0.5) == pytest.approx(0.9866142981514305, rel=1e-12)
    assert scheduled_lambda(1.0) == pytest.approx(0.9999092042625951, rel=1e-12)
    ps = np.linspace(0, 1, 11)
    lams = [scheduled_lambda(p) for p in ps]
    assert lams == sorted(lams) and all(0 <= v < 1 for v in lams)
    for bad in (-0.01, 1.0001):
        with pytest.raises(ValueError, match=r"training progress must lie in \[0, 1\], got"):
            scheduled_lambda(bad)


def test_fixed_lambda_overrides_the_schedule() -> None:
    dann = DannAligner(DannConfig(grl_lambda=0.3), latent_dim=4)
    assert dann.reversal_strength(0.0) == 0.3 == dann.reversal_strength(1.0)
    assert DannAligner(latent_dim=4).reversal_strength(0.5) == scheduled_lambda(0.5)
    with pytest.raises(ValueError, match=r"got 1\.5"):
        dann(*_pair(), progress=1.5)


def test_gradient_reversal_layer() -> None:
    x = torch.randn(5, 3, requires_grad=True)
    y = grad_reverse(x, 0.7)
    assert torch.equal(y, x)
    w = torch.randn(5, 3)
    (y * w).sum().backward()
    assert torch.allclose(x.grad, -0.7 * w)


def test_one_logit_bce_matches_a_manual_computation() -> None:
    zs, zt = _pair(n=7, shift=1.0)
    zt = zt[:5]
    dann = DannAligner(latent_dim=4)
    last = dann.discriminator.net[-1]
    assert isinstance(last, torch.nn.Linear) and last.out_features == 1
    with torch.no_grad():
        ls, lt = dann.discriminator(zs).numpy(), dann.discriminator(zt).numpy()
    assert ls.shape == (7,) and lt.shape == (5,)

    def sig(v: np.ndarray) -> np.ndarray:
        return 1 / (1 + np.exp(-v.astype(np.float64)))

    want = 0.5 * (-np.mean(np.log(sig(ls))) - np.mean(np.log(1 - sig(lt))))
    assert dann(zs, zt, progress=0.5).item() == pytest.approx(want, rel=1e-5)
    assert dann.stats["bce"] == pytest.approx(want, rel=1e-5)
    assert dann.stats["lambda"] == scheduled_lambda(0.5)
    acc = 0.5 * (np.mean(ls > 0) + np.mean(lt <= 0))
    assert dann.stats["accuracy"] == pytest.approx(acc)


def test_discriminator_learns_separable_robots() -> None:
    zs, zt = _pair(shift=3.0)
    torch.manual_seed(0)
    dann = DannAligner(latent_dim=4)
    opt = torch.optim.Adam(dann.parameters(), lr=1e-2)
    first = dann(zs, zt, progress=1.0).item()
    for _ in range(100):
        opt.zero_grad()
        dann(zs, zt, progress=1.0).backward()
        opt.step()
    last = dann(zs, zt, progress=1.0).item()
    assert last < 0.05 < first and dann.stats["accuracy"] == 1.0
    assert dann.divergence(zs, zt).item() == pytest.approx(math.log(2) - last, rel=1e-6)


def test_encoder_gradient_is_reversed_discriminator_gradient_is_not() -> None:
    zs, zt = _pair(shift=1.0)
    torch.manual_seed(0)
    dann = DannAligner(latent_dim=4)
    for p in (0.0, 0.3, 1.0):
        lam = scheduled_lambda(p)
        xs, xt = zs.clone().requires_grad_(), zt.clone().requires_grad_()
        dann.zero_grad()
        dann(xs, xt, progress=p).backward()
        rev = [xs.grad.clone(), xt.grad.clone()]
        disc_rev = [q.grad.clone() for q in dann.parameters()]
        ys, yt = zs.clone().requires_grad_(), zt.clone().requires_grad_()
        dann.zero_grad()
        dann.domain_loss(ys, yt).backward()
        for got, plain in zip(rev, (ys.grad, yt.grad), strict=True):
            assert torch.allclose(got, -lam * plain, atol=1e-7)
        for got, plain in zip(disc_rev, (q.grad for q in dann.parameters()), strict=True):
            assert torch.allclose(got, plain)
        if p > 0:
            assert (rev[0] * ys.grad).sum() < 0
    assert all(g.abs().sum() > 0 for g in disc_rev)


def test_parameters_exist_before_the_first_forward() -> None:
    dann = reg.aligners.create("dann", {"hidden": [32, 16]}, latent_dim=12)
    params = list(dann.parameters())
    assert params and not any(isinstance(p, torch.nn.UninitializedParameter) for p in params)
    assert dann.discriminator.net[0].in_features == 12
    assert [m.out_features for m in dann.discriminator.net if isinstance(m, torch.nn.Linear)] == [
        32,
        16,
        1,
    ]


def test_needs_latent_dim_and_valid_config() -> None:
    with pytest.raises(ValueError) as err:
        reg.aligners.create("dann")
    assert str(err.value) == (
        "the dann aligner needs the encoder's latent size: build it with "
        "from_config(config, latent_dim=encoder.latent_dim)"
    )
    with pytest.raises(ValidationError):
        DannConfig(hidden=(0,))
    with pytest.raises(ValidationError):
        DannConfig(grl_lambda=-1.0)


def test_trainer_trains_the_discriminator_within_progress_0_to_1(toy_data) -> None:
    torch.manual_seed(0)
    data = toy_data
    enc = CnnEncoder(CnnConfig(), n_features=data.n_features, window=data.window.length)
    model = autoencoder_for(enc, data)
    dann = DannAligner(latent_dim=enc.latent_dim)
    before = [p.detach().clone() for p in dann.parameters()]
    seen: list[float] = []
    forward = dann.forward

    def spy(zs: torch.Tensor, zt: torch.Tensor, *, progress: float = 0.0) -> torch.Tensor:
        seen.append(progress)
        return forward(zs, zt, progress=progress)

    dann.forward = spy  # type: ignore[method-assign]
    src, tgt = data.source.splits["train"], data.target.splits["train"]
    history = train_autoencoder(
        model, dann, src, tgt, TrainConfig(epochs=2, batch_size=128), seed=0
    )
    assert seen[0] == 0.0 and seen[-1] == 1.0
    assert max(seen) <= 1.0 and seen == sorted(seen)
    assert any(not torch.equal(b, p) for b, p in zip(before, dann.parameters(), strict=True))
    assert len(history.losses["aligner_lambda"]) == 2
    assert history.losses["aligner_lambda"][-1] == pytest.approx(scheduled_lambda(1.0))
