"""CORAL against numpy, and the ``none`` ablation aligner."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from dadyn import registry as reg
from dadyn.testing import check_aligner
from dadyn_aligners.coral import CoralAligner, coral_loss
from dadyn_aligners.none import NoAligner


def coral_numpy(x: np.ndarray, y: np.ndarray) -> float:
    d = x.shape[1]
    diff = np.cov(x, rowvar=False) - np.cov(y, rowvar=False)
    return float(np.sum(diff**2) / (4 * d * d))


def test_matches_numpy() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 6)) @ rng.normal(size=(6, 6))
    y = rng.normal(1.0, 2.0, size=(25, 6))
    got = CoralAligner(latent_dim=6)(torch.tensor(x), torch.tensor(y)).item()
    assert got == pytest.approx(coral_numpy(x, y), rel=1e-10)


def test_blind_to_translation_grows_with_scale() -> None:
    g = torch.Generator().manual_seed(0)
    a, b = torch.randn(400, 8, generator=g), torch.randn(400, 8, generator=g)
    assert coral_loss(a, a + 5.0).item() == pytest.approx(0.0, abs=1e-9)
    values = [coral_loss(a, b * s).item() for s in (1.0, 1.5, 2.0, 3.0)]
    assert values == sorted(values) and values[-1] > 100 * values[0]


def test_gradient_and_errors() -> None:
    x = torch.randn(30, 3, requires_grad=True)
    coral_loss(x, torch.randn(30, 3) * 2).backward()
    assert x.grad.abs().sum() > 0
    with pytest.raises(ValueError, match="at least 2 samples, got 1"):
        coral_loss(torch.zeros(1, 3), torch.zeros(4, 3))


def test_none_is_a_graph_attached_zero() -> None:
    x = torch.randn(16, 4, requires_grad=True)
    y = torch.randn(8, 4, dtype=torch.float32) + 10
    out = NoAligner(latent_dim=4)(x, y, progress=0.3)
    assert out.item() == 0.0 and out.ndim == 0 and out.requires_grad
    out.backward()
    assert torch.equal(x.grad, torch.zeros_like(x))
    assert NoAligner.aligns is False


def test_none_is_exempt_from_the_alignment_checks_only() -> None:
    check_aligner(NoAligner)

    class LeakyNone(NoAligner):
        def forward(self, z_source, z_target, *, progress=0.0):
            return 1e-3 * (z_source.mean() - z_target.mean())

    with pytest.raises(AssertionError, match=r"declares aligns = False but returned .*, not 0"):
        check_aligner(LeakyNone)


def test_entry_points() -> None:
    assert reg.aligners.load("coral") is CoralAligner
    assert reg.aligners.load("none") is NoAligner
