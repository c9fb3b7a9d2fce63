"""GRU, LSTM and Transformer encoders: shapes, time order, sizes, and a quick training run."""

from __future__ import annotations

import pytest
import torch
from pydantic import ValidationError

from dadyn import registry as reg
from dadyn.data.dataset import TransferDataset, build_dataset
from dadyn.models.sequence import (
    GruEncoder,
    LstmEncoder,
    TransformerConfig,
    TransformerEncoder,
    sinusoidal_positions,
)
from dadyn.train import TrainConfig, encode, train_autoencoder
from dadyn_aligners.mmd import MmdAligner
from tests.autoencoders import autoencoder_for
from tests.method.toy import toy_robot_recordings

SEQUENCE = ("gru", "lstm", "transformer")


@pytest.fixture(scope="module")
def toy_data() -> TransferDataset:
    return build_dataset(
        toy_robot_recordings("ucat", gain=2.0, seed=1),
        toy_robot_recordings("microcat", gain=1.0, seed=2),
        source_name="ucat",
        target_name="microcat",
    )


@pytest.mark.parametrize("name", SEQUENCE)
def test_shapes_and_latent_dim(name: str) -> None:
    enc = reg.encoders.create(name, {"latent_dim": 5}, n_features=7, window=12)
    assert enc.latent_dim == 5
    assert enc(torch.randn(3, 12, 7)).shape == (3, 5)


@pytest.mark.parametrize("name", SEQUENCE)
def test_the_order_of_samples_matters(name: str) -> None:
    """A sequence model that ignored time order (e.g. attention without positions) fails."""
    torch.manual_seed(0)
    enc = reg.encoders.create(name, {}, n_features=4, window=10).eval()
    x = torch.randn(2, 10, 4)
    with torch.no_grad():
        assert not torch.allclose(enc(x), enc(x.flip(1)), atol=1e-4)


@pytest.mark.parametrize("cls", [GruEncoder, LstmEncoder])
def test_recurrent_latent_is_the_state_at_the_last_sample(cls: type) -> None:
    torch.manual_seed(0)
    enc = cls.from_config(cls.Config(hidden=8, layers=2), n_features=3, window=6).eval()
    x = torch.randn(2, 6, 3)
    with torch.no_grad():
        out, _ = enc.rnn(x)
        assert torch.allclose(enc(x), enc.head(out[:, -1]))
        assert torch.allclose(enc(x[:, :4]), enc.head(enc.rnn(x[:, :4])[0][:, -1]))
    assert enc.rnn.num_layers == 2 and enc.rnn.hidden_size == 8


def test_sinusoidal_positions() -> None:
    code = sinusoidal_positions(5, 6)
    assert code.shape == (5, 6)
    assert torch.equal(code[0], torch.tensor([0.0, 1.0, 0.0, 1.0, 0.0, 1.0]))
    assert code[3, 2].item() == pytest.approx(torch.sin(torch.tensor(3 / 10000 ** (2 / 6))).item())
    assert sinusoidal_positions(4, 5).shape == (4, 5)


def test_transformer_config_checks() -> None:
    with pytest.raises(ValueError) as err:
        TransformerEncoder(TransformerConfig(d_model=30, heads=4), n_features=3, window=8)
    assert str(err.value) == "transformer d_model 30 is not divisible by heads 4"
    with pytest.raises(ValidationError):
        TransformerConfig(pool="max")
    enc = TransformerEncoder(TransformerConfig(pool="last"), n_features=3, window=8)
    assert enc(torch.randn(2, 8, 3)).shape == (2, 16)
    assert enc(torch.randn(2, 11, 3)).shape == (2, 16)


@pytest.mark.parametrize("name", SEQUENCE)
def test_trains_in_the_autoencoder(name: str, toy_data) -> None:
    torch.manual_seed(0)
    enc = reg.encoders.create(
        name, {}, n_features=toy_data.n_features, window=toy_data.window.length
    )
    model = autoencoder_for(enc, toy_data, hidden=32)
    idx = torch.arange(128)
    src = toy_data.source.splits["train"].subset(idx)
    tgt = toy_data.target.splits["train"].subset(idx)
    before = {k: v.clone() for k, v in enc.state_dict().items()}
    history = train_autoencoder(
        model,
        MmdAligner(latent_dim=enc.latent_dim),
        src,
        tgt,
        TrainConfig(epochs=3, batch_size=128),
        seed=0,
    )
    recon = history.losses["recon"]
    assert all(torch.isfinite(torch.tensor(recon))) and recon[-1] < recon[0]
    assert all(not torch.equal(before[k], v) for k, v in enc.state_dict().items())
    assert encode(enc, src).shape == (128, 16)
