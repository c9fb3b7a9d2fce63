"""The linear probe: ridge on standardised latents, α chosen on the validation set."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.linear_model import Ridge
from sklearn.preprocessing import StandardScaler

from dadyn.models.linear_probe import LinearProbe, LinearProbeConfig


def _data(n: int, seed: int, noise: float) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(n, 6))
    w = np.array([[1.0, 0, 0], [0, 2.0, 0], [0, 0, -1.0], [0.5, 0, 0], [0, 0, 0], [0, 0, 0]])
    return z, z @ w + noise * rng.normal(size=(n, 3))


def test_alpha_is_the_validation_minimiser() -> None:
    z, y = _data(60, 0, 0.5)
    zv, yv = _data(400, 1, 0.5)
    alphas = (1e-3, 1.0, 30.0, 1000.0)
    probe = LinearProbe(LinearProbeConfig(alphas=alphas)).fit(z, y, zv, yv)
    scale = y.std(axis=0)
    errors = {}
    for a in alphas:
        sc = StandardScaler().fit(z)
        pred = Ridge(alpha=a).fit(sc.transform(z), y).predict(sc.transform(zv))
        errors[a] = float(np.mean(((yv - pred) / scale) ** 2))
    assert probe.alpha == min(errors, key=errors.get)
    assert probe.val_mse[probe.alpha] == pytest.approx(errors[probe.alpha], rel=1e-9)


def test_recovers_a_linear_map() -> None:
    z, y = _data(500, 2, 0.01)
    zv, yv = _data(200, 3, 0.01)
    probe = LinearProbe().fit(z, y, zv, yv)
    zt, yt = _data(200, 4, 0.0)
    assert np.sqrt(np.mean((probe.predict(zt) - yt) ** 2)) < 0.02


def test_errors() -> None:
    with pytest.raises(RuntimeError, match="not fitted"):
        LinearProbe().predict(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="needs training and validation samples"):
        LinearProbe().fit(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((2, 3)), np.zeros((2, 3)))


def test_stats_hold_the_chosen_alpha() -> None:
    z, y = _data(60, 0, 0.5)
    zv, yv = _data(100, 1, 0.5)
    probe = LinearProbe(LinearProbeConfig(alphas=(1e-3, 1000.0)))
    assert probe.stats == {}
    probe.fit(z, y, zv, yv)
    assert probe.stats == {"alpha": probe.alpha}
    assert probe.stats["alpha"] == min(probe.val_mse, key=probe.val_mse.get)
