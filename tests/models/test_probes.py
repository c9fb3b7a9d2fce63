"""The knn and mlp probes: choices made on validation, checked against direct computations."""

from __future__ import annotations

import numpy as np
import pytest

from dadyn.models.knn_probe import KnnProbe, KnnProbeConfig
from dadyn.models.linear_probe import LinearProbe
from dadyn.models.mlp_probe import MlpProbe, MlpProbeConfig


def _nonlinear(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(n, 4))
    y = np.stack([np.sin(2 * z[:, 0]), z[:, 1] ** 2, np.tanh(z[:, 2] * z[:, 3])], axis=1)
    return z, y + 0.02 * rng.normal(size=y.shape)


def _knn_by_hand(z: np.ndarray, y: np.ndarray, q: np.ndarray, k: int) -> np.ndarray:
    mean, std = z.mean(axis=0), z.std(axis=0)
    a, b = (z - mean) / std, (q - mean) / std
    d = ((b[:, None, :] - a[None, :, :]) ** 2).sum(axis=2)
    nearest = np.argsort(d, axis=1, kind="stable")[:, :k]
    return y[nearest].mean(axis=1)


def test_knn_picks_the_k_with_the_lowest_validation_error() -> None:
    z, y = _nonlinear(300, 0)
    z_val, y_val = _nonlinear(100, 1)
    grid = (1, 3, 9, 27)
    probe = KnnProbe(KnnProbeConfig(neighbours=grid, weights="uniform")).fit(z, y, z_val, y_val)
    scale = y.std(axis=0) + 1e-12
    by_hand = {
        k: float(np.mean(((y_val - _knn_by_hand(z, y, z_val, k)) / scale) ** 2)) for k in grid
    }
    best = min(by_hand, key=by_hand.__getitem__)
    assert probe.stats == {"k": float(best)}
    assert probe.val_mse == pytest.approx(by_hand)
    np.testing.assert_allclose(probe.predict(z_val), _knn_by_hand(z, y, z_val, best), atol=1e-12)


def test_knn_skips_k_larger_than_the_training_set() -> None:
    z, y = _nonlinear(5, 0)
    probe = KnnProbe(KnnProbeConfig(neighbours=(2, 50))).fit(z, y, z, y)
    assert list(probe.val_mse) == [2]


def test_mlp_keeps_the_best_validation_epoch_and_stops_after_patience() -> None:
    z, y = _nonlinear(400, 0)
    z_val, y_val = _nonlinear(150, 1)
    cfg = MlpProbeConfig(hidden=(32,), max_epochs=60, patience=5, lr=3e-3)
    probe = MlpProbe(cfg).fit(z, y, z_val, y_val)
    curve = probe.val_curve
    best = int(np.argmin(curve)) + 1
    assert probe.stats["epoch"] == best
    assert len(curve) == cfg.max_epochs or len(curve) == best + cfg.patience
    scale = y.std(axis=0) + 1e-12
    again = float(np.mean(((y_val - probe.predict(z_val)) / scale) ** 2))
    assert probe.stats["val_mse"] == pytest.approx(again, rel=1e-9)
    assert again == pytest.approx(min(curve), rel=1e-9)


def test_mlp_and_knn_beat_the_linear_probe_on_a_nonlinear_map() -> None:
    z, y = _nonlinear(800, 0)
    z_val, y_val = _nonlinear(200, 1)
    z_test, y_test = _nonlinear(200, 2)

    def mse(probe) -> float:
        return float(np.mean((probe.fit(z, y, z_val, y_val).predict(z_test) - y_test) ** 2))

    linear = mse(LinearProbe())
    assert mse(MlpProbe(MlpProbeConfig(max_epochs=100))) < 0.5 * linear
    assert mse(KnnProbe()) < 0.8 * linear


@pytest.mark.parametrize("cls", [KnnProbe, MlpProbe, LinearProbe])
def test_bad_training_sets_are_refused_naming_the_probe(cls) -> None:
    z, y = _nonlinear(20, 0)
    with pytest.raises(ValueError, match=f"the {cls.name} probe needs training and validation"):
        cls().fit(z[:0], y[:0], z, y)
    with pytest.raises(ValueError, match=f"the {cls.name} probe got 20 training latents for 19"):
        cls().fit(z, y[:19], z, y)


def test_an_unfitted_probe_says_so() -> None:
    with pytest.raises(RuntimeError, match="not fitted"):
        KnnProbe().predict(np.zeros((2, 4)))
    with pytest.raises(RuntimeError, match="not fitted"):
        MlpProbe().predict(np.zeros((2, 4)))


def test_a_bad_k_is_refused() -> None:
    with pytest.raises(ValueError, match="every k must be at least 1"):
        KnnProbeConfig(neighbours=(0, 3))
