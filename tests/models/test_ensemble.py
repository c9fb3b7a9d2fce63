"""The recurrent ensemble: grouped GRUs against torch's GRU, its variance, loss and augmentation."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from dadyn.experiment import ExperimentConfig, resolve_config
from dadyn.models.ensemble import DeepVlConfig, DeepVlEncoder, EnsembleRegressor, GroupedGru
from dadyn.registry import PluginConfigError


def test_each_member_is_a_torch_gru_with_its_weights() -> None:
    torch.manual_seed(0)
    grouped = GroupedGru(members=3, n_in=5, hidden=4, layers=2)
    x = torch.randn(6, 7, 5)
    h = grouped(x)
    for m in range(3):
        ref = nn.GRU(5, 4, num_layers=2, batch_first=True)
        with torch.no_grad():
            for k in range(2):
                getattr(ref, f"weight_ih_l{k}").copy_(grouped.w_ih[k][m])
                getattr(ref, f"weight_hh_l{k}").copy_(grouped.w_hh[k][m])
                getattr(ref, f"bias_ih_l{k}").copy_(grouped.b_ih[k][m])
                getattr(ref, f"bias_hh_l{k}").copy_(grouped.b_hh[k][m])
        out, _ = ref(x)
        torch.testing.assert_close(h[m], out[:, -1], rtol=1e-5, atol=1e-6)


def _model(**params) -> EnsembleRegressor:
    torch.manual_seed(1)
    enc = DeepVlEncoder(
        DeepVlConfig(members=4, hidden=6, layers=1, **params), n_features=5, window=8
    )
    return EnsembleRegressor(
        enc, gain_columns=torch.tensor([1, 3]), gain_shift=torch.tensor([[0.5, -1.0], [2.0, 0.0]])
    )


def test_the_variance_is_the_spread_plus_the_mean_variance() -> None:
    model = _model()
    x = torch.randn(10, 8, 5)
    mean, var = model.members_out(x)
    per_member = [(mean[m], var[m]) for m in range(4)]
    mu = sum(p[0] for p in per_member) / 4
    spread = sum((p[0] - mu) ** 2 for p in per_member) / 4
    noise = sum(p[1] for p in per_member) / 4
    got_mean, got_var = model.mean_and_variance(x)
    torch.testing.assert_close(got_mean, mu)
    torch.testing.assert_close(got_var, spread + noise)
    torch.testing.assert_close(model(x), mu)


def test_the_loss_is_the_mse_before_nll_from_and_the_gaussian_nll_after() -> None:
    model = _model(nll_from=0.5, gain_sigma=0.0)
    x, y = torch.randn(10, 8, 5), torch.randn(10, 3)
    mean, var = model.members_out(x)
    mse = ((mean - y) ** 2).mean()
    nll = (0.5 * (torch.log(2 * torch.pi * var) + (mean - y) ** 2 / var)).mean()
    torch.testing.assert_close(model.training_loss(x, y, progress=0.49), mse)
    torch.testing.assert_close(model.training_loss(x, y, progress=0.5), nll)


def test_the_gain_scales_the_si_command_and_nothing_else() -> None:
    model = _model(gain_sigma=0.1)
    x = torch.randn(64, 8, 5)
    domain = torch.randint(0, 2, (64,))
    out = model.augment(x, domain)
    torch.testing.assert_close(out[:, :, [0, 2, 4]], x[:, :, [0, 2, 4]])
    shift = model.gain_shift[domain][:, None, :]
    gain = (out[:, :, [1, 3]] + shift) / (x[:, :, [1, 3]] + shift)
    torch.testing.assert_close(gain, gain[:, :1].expand_as(gain), rtol=1e-4, atol=1e-4)
    assert 0.05 < float(gain[:, 0].std()) < 0.2


def test_no_gain_leaves_the_window_as_it_is() -> None:
    model = _model(gain_sigma=0.0)
    x = torch.randn(4, 8, 5)
    assert model.augment(x, None) is x


def test_an_ensemble_of_no_members_is_refused_naming_the_option() -> None:
    config = ExperimentConfig(baseline_encoder={"name": "deepvl", "params": {"members": 0}})
    with pytest.raises(PluginConfigError, match=r"baseline_encoder\.params\.members"):
        resolve_config(config)


def test_the_encoder_latent_is_every_members_state() -> None:
    enc = DeepVlEncoder(DeepVlConfig(members=3, hidden=4, layers=1), n_features=5, window=8)
    assert enc(torch.randn(2, 8, 5)).shape == (2, enc.latent_dim) == (2, 12)
