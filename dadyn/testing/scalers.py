"""The scaler check."""

from __future__ import annotations

from typing import Any

import numpy as np

from dadyn.data.features import feature_names
from dadyn.data.scaler import Scaler, ScalerInput, Scaling
from dadyn.errors import DadynError
from dadyn.plugin import PluginConfig
from dadyn.robot import RobotDescriptor
from dadyn.testing.contract import (
    _build,
    _fail,
    check_config,
    check_contract,
)


def scaler_inputs(
    descriptors: tuple[RobotDescriptor, RobotDescriptor] | None = None,
    *,
    n: int = 400,
    seed: int = 0,
) -> tuple[ScalerInput, ScalerInput]:
    """A source and a target of the built-in robots' fin layout, each with two read-only
    training recordings of ``n`` samples: features of robot-specific means and spreads,
    amplitudes in [0.1, 0.9] rad, frequencies in [0.5, 2.5] Hz, pressure near 1.1 bar.

    ``descriptors`` default to the installed ``ucat`` and ``microcat`` robots'.
    """
    if descriptors is None:
        from dadyn.registry import registry

        robots = registry("robots")
        descriptors = (robots.create("ucat").descriptor(), robots.create("microcat").descriptor())
    names = tuple(feature_names(4))
    rng = np.random.default_rng(seed)
    out = []
    for d, (desc, gain) in enumerate(zip(descriptors, (1.0, 0.3), strict=True)):
        recs = {}
        for k in range(2):
            x = rng.normal(0.1 * gain, gain, size=(n, len(names)))
            for j, name in enumerate(names):
                if name.endswith("_amp"):
                    x[:, j] = rng.uniform(0.1, 0.9, n)
                elif name.endswith("_freq"):
                    x[:, j] = rng.uniform(0.5, 2.5, n)
                elif name == "pressure":
                    x[:, j] = 110_000.0 + 500.0 * gain * rng.normal(size=n)
            x.setflags(write=False)
            recs[f"train-{k:03d}"] = x
        out.append(ScalerInput(f"robot{d}", names, recs, desc))
    return out[0], out[1]


def _fit_scaler(cls: type, scaler: Scaler, inputs: tuple[ScalerInput, ScalerInput]) -> Any:
    try:
        return scaler.fit(*inputs)
    except ValueError as exc:
        if "read-only" in str(exc) or "not writeable" in str(exc):
            raise _fail(cls, f"fit modified its input features in place: {exc}") from exc
        raise


def check_scaler(
    cls: type,
    config: PluginConfig | None = None,
    *,
    descriptors: tuple[RobotDescriptor, RobotDescriptor] | None = None,
    seed: int = 0,
) -> None:
    """Check a scaler class against the scaler contract; raise AssertionError if broken.

    Built by ``from_config(config)``, ``fit(source, target)`` on :func:`scaler_inputs` must
    return two :class:`~dadyn.data.scaler.Scaling` of the features' width, without writing to
    its (read-only) inputs, the same for a second fit; each scaling's inverse must undo it
    (features and labels), it must save and reload exactly (``to_dict`` through JSON), and the
    scaled source features must be finite. A constant feature column must be refused with a
    :class:`~dadyn.errors.DadynError` naming the column, or scaled finitely. Labels never
    reach a scaler (:class:`~dadyn.data.scaler.ScalerInput` holds none), so it cannot use the
    target's.
    """
    import json

    check_contract(cls, Scaler)
    cfg = check_config(cls, config)
    inputs = scaler_inputs(descriptors, seed=seed)
    scaler = _build(cls, cfg, seed, {})
    if not isinstance(scaler, Scaler):
        raise _fail(cls, f"from_config built a {type(scaler).__name__}, not a Scaler")
    fitted = _fit_scaler(cls, scaler, inputs)
    if not (isinstance(fitted, tuple) and len(fitted) == 2):
        raise _fail(cls, f"fit returned {type(fitted).__name__}, not a (source, target) pair")
    again = _fit_scaler(cls, _build(cls, cfg, seed, {}), inputs)
    y = np.random.default_rng(seed).normal(0, 0.1, size=(50, 3)).astype(np.float32)
    for inp, s, s2 in zip(inputs, fitted, again, strict=True):
        if not isinstance(s, Scaling):
            raise _fail(cls, f"fit gave {inp.robot} a {type(s).__name__}, not a Scaling")
        if s.n_features != len(inp.feature_names):
            raise _fail(
                cls, f"fit gave {inp.robot} {s.n_features} features, not {len(inp.feature_names)}"
            )
        if not s.equals(s2):
            raise _fail(cls, "is not deterministic: two fits on the same input differ")
        x = inp.features
        if not np.allclose(s.inverse_features(s.features(x)), x, rtol=1e-9, atol=1e-9):
            raise _fail(cls, f"inverse_features does not undo features for {inp.robot}")
        if not np.allclose(s.inverse_labels(s.labels(y)), y, rtol=1e-6, atol=1e-8):
            raise _fail(cls, f"inverse_labels does not undo labels for {inp.robot}")
        if not s.equals(Scaling.from_dict(json.loads(json.dumps(s.to_dict())))):
            raise _fail(cls, f"{inp.robot}'s scaling does not reload from its saved form")
    if not np.isfinite(fitted[0].features(inputs[0].features)).all():
        raise _fail(cls, "scaled the source's training features to non-finite values")
    _check_constant_column(cls, cfg, seed, inputs)


def _check_constant_column(
    cls: type, cfg: PluginConfig, seed: int, inputs: tuple[ScalerInput, ScalerInput]
) -> None:
    src, tgt = inputs
    j = src.index("acc_y")
    flat = {}
    for rid, x in src.recordings.items():
        x = x.copy()
        x[:, j] = 0.25
        x.setflags(write=False)
        flat[rid] = x
    bad = ScalerInput(src.robot, src.feature_names, flat, src.descriptor)
    try:
        fitted = _fit_scaler(cls, _build(cls, cfg, seed, {}), (bad, tgt))
    except DadynError as exc:
        if "acc_y" not in str(exc):
            raise _fail(cls, f"refused a constant column without naming it: {exc}") from exc
        return
    except Exception as exc:
        raise _fail(
            cls, f"raised {type(exc).__name__} on a constant column, not a DadynError: {exc}"
        ) from exc
    if not np.isfinite(fitted[0].features(bad.features)).all():
        raise _fail(cls, "scaled a constant column to non-finite values")
