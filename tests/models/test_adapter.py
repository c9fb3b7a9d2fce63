"""The residual adapter starts as its frozen base and trains only its own parameters."""

from __future__ import annotations

import torch

from dadyn.models.adapter import ResidualAdapter
from dadyn.models.baseline import Regressor
from dadyn.models.sequence import GruConfig, GruEncoder


def _base() -> Regressor:
    torch.manual_seed(0)
    return Regressor(GruEncoder(GruConfig(hidden=8, latent_dim=4), n_features=5, window=6))


def test_the_adapter_starts_as_its_base() -> None:
    base = _base()
    adapter = ResidualAdapter(base, 5)
    x = torch.randn(7, 6, 5)
    torch.testing.assert_close(adapter(x), base(x))


def test_only_the_adapter_is_trained() -> None:
    adapter = ResidualAdapter(_base(), 5)
    before = {k: v.clone() for k, v in adapter.base.state_dict().items()}
    own = adapter.adapted_parameters()
    assert all(not p.requires_grad for p in adapter.base.parameters())
    opt = torch.optim.Adam(own, lr=0.1)
    x, y = torch.randn(32, 6, 5), torch.randn(32, 3)
    for _ in range(5):
        opt.zero_grad()
        torch.nn.functional.mse_loss(adapter.train()(x), y).backward()
        opt.step()
    for k, v in adapter.base.state_dict().items():
        torch.testing.assert_close(v, before[k], rtol=0, atol=0)
    assert not torch.equal(adapter.gain, torch.ones(5))
    assert not adapter.base.training
