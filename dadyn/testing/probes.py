"""The probe check."""

from __future__ import annotations

from typing import Any

import numpy as np

from dadyn.models.probe import Probe
from dadyn.plugin import PluginConfig
from dadyn.testing.contract import (
    _build,
    _check_stats,
    _fail,
    check_config,
    check_contract,
)


def _probe_data(n: int, dim: int, seed: int) -> tuple[np.ndarray, ...]:
    """Train and validation latents (n × dim) with labels (n × 3) linear in them, plus noise."""
    rng = np.random.default_rng(seed)
    w = rng.normal(size=(dim, 3))
    out = []
    for _ in range(2):
        z = rng.normal(size=(n, dim))
        out += [z, z @ w + 0.05 * rng.normal(size=(n, 3))]
    return tuple(out)


def _check_predictions(cls: type, pred: object, n: int, what: str) -> np.ndarray:
    if not isinstance(pred, np.ndarray):
        raise _fail(cls, f"predict on {what} returned a {type(pred).__name__}, not an ndarray")
    if pred.shape != (n, 3):
        raise _fail(cls, f"predict on {what} returned shape {pred.shape}, expected {(n, 3)} (N, 3)")
    if not np.issubdtype(pred.dtype, np.floating) or not np.isfinite(pred).all():
        raise _fail(cls, f"predict on {what} returned non-finite or non-floating labels")
    return pred


def check_probe(
    cls: type,
    config: PluginConfig | None = None,
    *,
    dim: int = 6,
    n: int = 200,
    seed: int = 0,
    **kwargs: Any,
) -> None:
    """Check a probe class against the probe contract; raise AssertionError if broken.

    Built by ``from_config(config)``, ``fit(z, y, z_val, y_val)`` must return the probe itself
    and leave ``stats`` a dict of numbers; ``predict(z)`` must map (N, D) latents to (N, 3)
    finite labels, the same for the same fit; and on labels that are a linear map of the
    latents plus a little noise, it must explain most of the validation variance (R² > 0.5).
    """
    check_contract(cls, Probe)
    cfg = check_config(cls, config)
    z, y, z_val, y_val = _probe_data(n, dim, seed)
    probe = _build(cls, cfg, seed, kwargs)
    if not isinstance(probe, Probe):
        raise _fail(cls, f"from_config built a {type(probe).__name__}, not a Probe")
    try:
        _check_stats(cls, probe.stats, "construction")
    except AttributeError as exc:
        raise _fail(cls, "has no stats: its constructor must call super().__init__()") from exc
    fitted = probe.fit(z, y, z_val, y_val)
    if fitted is not probe:
        raise _fail(cls, f"fit returned {type(fitted).__name__} {fitted!r}, not the probe (self)")
    _check_stats(cls, probe.stats, "fit")
    pred = _check_predictions(cls, probe.predict(z_val), n, f"({n}, {dim}) latents")
    _check_predictions(cls, probe.predict(z_val[:7]), 7, f"(7, {dim}) latents")
    again = _build(cls, cfg, seed, kwargs).fit(z, y, z_val, y_val).predict(z_val)
    if not np.array_equal(np.asarray(again), pred):
        raise _fail(cls, "is not deterministic: two fits on the same data predict differently")
    r2 = 1.0 - float(((pred - y_val) ** 2).sum() / ((y_val - y_val.mean(axis=0)) ** 2).sum())
    if not r2 > 0.5:
        raise _fail(cls, f"explains R² = {r2:.3g} of labels linear in the latents, expected > 0.5")
