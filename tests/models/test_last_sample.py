"""The encoders' ``last_sample`` option: the window's last sample beside the pooled features."""

from __future__ import annotations

import pytest
import torch

from dadyn.models.cnn import CnnEncoder
from dadyn.models.sequence import GruEncoder, LstmEncoder, TransformerEncoder
from dadyn.testing import check_encoder

F, T = 6, 20
ENCODERS = [CnnEncoder, GruEncoder, LstmEncoder, TransformerEncoder]


@pytest.mark.parametrize("cls", ENCODERS, ids=lambda c: c.name)
def test_every_built_in_encoder_conforms_with_the_last_sample(cls) -> None:
    check_encoder(cls, cls.Config(last_sample=True), n_features=F, window=T)


def test_the_flat_cnn_latent_ends_with_the_last_sample_itself() -> None:
    plain = CnnEncoder(CnnEncoder.Config(dense=False), n_features=F, window=T)
    last = CnnEncoder(CnnEncoder.Config(dense=False, last_sample=True), n_features=F, window=T)
    assert last.latent_dim == plain.latent_dim + F
    last.load_state_dict(plain.state_dict())
    x = torch.randn(4, T, F)
    z = last(x)
    torch.testing.assert_close(z[:, -F:], x[:, -1])
    torch.testing.assert_close(z[:, :-F], plain(x))


@pytest.mark.parametrize("cls", [GruEncoder, LstmEncoder, TransformerEncoder], ids=lambda c: c.name)
def test_the_head_reads_the_last_sample(cls) -> None:
    torch.manual_seed(0)
    enc = cls(cls.Config(last_sample=True), n_features=F, window=T).eval()
    width = enc.head.in_features
    plain = cls(cls.Config(), n_features=F, window=T)
    assert width == plain.head.in_features + F
    with torch.no_grad():
        enc.head.weight[:, : width - F] = 0.0
        enc.head.bias.zero_()
    x = torch.randn(3, T, F)
    want = x[:, -1] @ enc.head.weight[:, width - F :].T
    torch.testing.assert_close(enc(x), want)


def test_off_by_default_and_the_same_weights_as_before() -> None:
    cfg = CnnEncoder.Config()
    assert cfg.last_sample is False
    keys = set(CnnEncoder(cfg, n_features=F, window=T).state_dict())
    assert keys == {"conv.weight", "conv.bias", "head.1.weight", "head.1.bias", "head.3.weight",
                    "head.3.bias"}  # fmt: skip
