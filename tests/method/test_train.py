"""Training: determinism, the gradient path of the alignment term, divergence errors."""

from __future__ import annotations

import pytest
import torch

from dadyn import registry as reg
from dadyn.experiment import MODELS, ExperimentConfig, run_experiment
from dadyn.models.aligner import Aligner
from dadyn.models.autoencoder import Autoencoder
from dadyn.models.cnn import CnnConfig, CnnEncoder
from dadyn.plugin import PluginConfig
from dadyn.train import TrainConfig, TrainingDivergedError, train_autoencoder
from dadyn_aligners.mmd import MmdAligner

FAST = TrainConfig(epochs=2, batch_size=128)


def _model(data) -> Autoencoder:
    torch.manual_seed(0)
    enc = CnnEncoder(CnnConfig(), n_features=data.n_features, window=data.window.length)
    return Autoencoder(
        enc,
        n_domains=2,
        window=data.window.length,
        n_features=data.n_features,
        action_dim=data.action_dim,
    )


def test_alignment_gradient_reaches_the_encoder(toy_data) -> None:
    model = _model(toy_data)
    src, tgt = toy_data.source.splits["train"], toy_data.target.splits["train"]
    idx = torch.arange(64)
    loss = MmdAligner(latent_dim=16)(model.encoder(src.x(idx)), model.encoder(tgt.x(idx)))
    loss.backward()
    grads = [p.grad for p in model.encoder.parameters()]
    assert all(g is not None for g in grads)
    assert sum(g.abs().sum().item() for g in grads) > 0
    assert all(p.grad is None for p in model.decoders.parameters())


def test_alignment_term_moves_the_latents_together(toy_data) -> None:
    """Training with λ_align = 5 leaves a smaller MMD between the robots than λ_align = 0."""
    src, tgt = toy_data.source.splits["train"], toy_data.target.splits["train"]
    out = {}
    for lam in (0.0, 5.0):
        model = _model(toy_data)
        cfg = TrainConfig(epochs=4, batch_size=128, lambda_align=lam)
        train_autoencoder(model, MmdAligner(latent_dim=16), src, tgt, cfg, seed=0)
        with torch.no_grad():
            out[lam] = MmdAligner(latent_dim=16)(
                model.encoder(src.x()), model.encoder(tgt.x())
            ).item()
    assert out[5.0] < 0.5 * out[0.0]


def test_same_seed_same_result(toy_data) -> None:
    cfg = ExperimentConfig(train=FAST, seed=3)
    a = run_experiment(cfg, data=toy_data)
    b = run_experiment(cfg, data=toy_data)
    assert a.table.equals(b.table)
    c = run_experiment(cfg.model_copy(update={"seed": 4}), data=toy_data)
    assert not a.table.equals(c.table)


def test_five_models_each_test_recording(toy_data) -> None:
    res = run_experiment(ExperimentConfig(train=FAST), data=toy_data)
    assert list(res.table["model"]) == list(MODELS)
    assert set(res.per_recording["recording"]) == {"test-000", "test-001"}
    assert len(res.per_recording) == 2 * len(MODELS)
    row = res.per_recording[res.per_recording["model"] == "target-only"]
    assert res.table.loc[0, "rmse_vx"] == pytest.approx(row["rmse_vx"].mean())


class NanAligner(Aligner):
    name = "nan-test"

    class Config(PluginConfig):
        pass

    def __init__(self, config=None, *, latent_dim: int) -> None:
        super().__init__(latent_dim=latent_dim)

    def forward(self, z_source, z_target, *, progress=0.0):
        return (z_source.sum() + z_target.sum()) * float("nan")


def test_nan_loss_names_the_term(toy_data) -> None:
    with reg.aligners.registered(NanAligner):
        cfg = ExperimentConfig(aligner={"name": "nan-test"}, train=FAST)
        with pytest.raises(TrainingDivergedError) as err:
            run_experiment(cfg, data=toy_data)
    assert str(err.value) == (
        "autoencoder: loss term L_align is nan at epoch 1, step 1; "
        "lower the learning rate or check the input scaling"
    )
