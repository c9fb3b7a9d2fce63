"""Training: determinism, the gradient path of the alignment term, divergence errors."""

from __future__ import annotations

import pytest
import torch

from dadyn import registry as reg
from dadyn.data.batches import PairedBatches
from dadyn.experiment import (
    MODELS,
    TARGET_ONLY,
    ExperimentConfig,
    build_autoencoder,
    run_experiment,
)
from dadyn.models.aligner import Aligner
from dadyn.models.autoencoder import Autoencoder
from dadyn.plugin import PluginConfig
from dadyn.train import TrainConfig, TrainingDivergedError, autoencoder_losses, train_autoencoder
from dadyn_aligners.mmd import MmdAligner

FAST = TrainConfig(epochs=2, batch_size=128)


def _model(data) -> Autoencoder:
    return build_autoencoder(ExperimentConfig(), data)[0]


def _batch(data, n: int = 16) -> tuple[torch.Tensor, ...]:
    src, tgt = data.source.splits["train"], data.target.splits["train"]
    return PairedBatches([src, tgt]).gather([torch.arange(n), torch.arange(n)])


def test_loss_terms_match_their_definition(toy_data) -> None:
    """Each term against a direct computation: per-robot decoders, the dynamics target, and
    the weighted total."""
    model, aligner = _model(toy_data), MmdAligner(latent_dim=16)
    x, x_next, a = _batch(toy_data)
    cfg = TrainConfig(lambda_dyn=0.3, lambda_align=2.0)
    terms = autoencoder_losses(model, aligner, x, x_next, a, 16, cfg)
    with torch.no_grad():
        z, z_next = model.encoder(x), model.encoder(x_next)
        recon_s = ((model.decoders[0](z[:16]) - x[:16]) ** 2).mean()
        recon_t = ((model.decoders[1](z[16:]) - x[16:]) ** 2).mean()
        dyn = ((model.dynamics(z, a) - z_next) ** 2).mean()
        align = aligner(z[:16], z[16:])
    assert terms.recon.item() == pytest.approx(((recon_s + recon_t) / 2).item(), rel=1e-6)
    assert terms.dyn.item() == pytest.approx(dyn.item(), rel=1e-6)
    assert terms.align.item() == pytest.approx(align.item(), rel=1e-6)
    want = terms.recon + 0.3 * terms.dyn + 2.0 * terms.align
    assert terms.total.item() == pytest.approx(want.item(), rel=1e-6)


@pytest.mark.parametrize("detach", [True, False])
def test_dynamics_target_sends_a_gradient_only_when_not_detached(toy_data, detach) -> None:
    model = _model(toy_data)
    x, x_next, a = _batch(toy_data)
    cfg = TrainConfig(detach_dyn_target=detach)
    x_next.requires_grad_(True)
    dyn = autoencoder_losses(model, MmdAligner(latent_dim=16), x, x_next, a, 16, cfg).dyn
    (grad,) = torch.autograd.grad(dyn, x_next, allow_unused=True)
    assert (grad is None) == detach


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


@pytest.mark.slow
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
    row = res.per_recording[res.per_recording["model"] == TARGET_ONLY]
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
