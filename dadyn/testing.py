"""Conformance checks for plugins of every group, for the plugin authors' own tests.

Each check is a plain function that raises :class:`AssertionError` with a message naming the
plugin and what it got wrong, so it drops into any test runner::

    from dadyn.testing import check_aligner, check_encoder, check_probe, check_robot, check_scaler
    # and check_executor for an executors plugin, check_row_set for a rows plugin

    def test_my_aligner_conforms() -> None:
        check_aligner(MyAligner)

    def test_my_encoder_conforms() -> None:
        check_encoder(MyEncoder, n_features=22, window=50)

Each checks what its group's base class declares (:class:`~dadyn.models.aligner.Aligner`,
:class:`~dadyn.models.encoder.Encoder`, :class:`~dadyn.models.probe.Probe`,
:class:`~dadyn.robot.Robot`, :class:`~dadyn.data.scaler.Scaler`,
:class:`~dadyn.execution.executor.Executor`, :class:`~dadyn.experiment.row_set.RowSet`), after
the contract every
plugin meets (``name``, a frozen ``Config`` that forbids unknown keys and round-trips,
``from_config``).

What an aligner must show: a scalar loss, ≈ 0 for two samples of one distribution, growing
with a shift, a non-zero gradient to its inputs, the same value under the same seed, its
``stats`` a dict of numbers, and a Config that round-trips. "The loss goes down" proves none
of this. It is built as the experiment builds it, ``from_config(config, latent_dim=D)``.

The ≈ 0 and growth checks measure :meth:`~dadyn.models.aligner.Aligner.divergence` (the loss
itself unless the aligner overrides it, as an adversarial one does, whose loss is its
discriminator's cross-entropy). An aligner with trainable parameters has them fitted first
(Adam on the aligner's own parameters, minimising ``forward`` as the trainer does) and is
measured on fresh samples, so that a critic's overfitting does not pass for a divergence. An
aligner that deliberately aligns nothing (the ``none`` ablation) declares ``aligns = False``;
it must then return exactly 0, still attached to the graph.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import torch
from pydantic import ValidationError
from torch import nn

from dadyn.data.features import feature_names
from dadyn.data.scaler import Scaler, ScalerInput, Scaling
from dadyn.errors import DadynError
from dadyn.execution.executor import Executor
from dadyn.models.aligner import Aligner
from dadyn.models.encoder import Encoder
from dadyn.models.probe import Probe
from dadyn.plugin import PluginConfig, contract_problems
from dadyn.robot import Robot, RobotDescriptor

__all__ = [
    "SHIFTS",
    "check_aligner",
    "check_config",
    "check_contract",
    "check_encoder",
    "check_executor",
    "check_probe",
    "check_robot",
    "check_row_set",
    "check_scaler",
    "executor_job",
    "fit_aligner",
    "scaler_inputs",
]

SHIFTS: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0)
"""Shifts s of the target sample in the growth check: z ↦ (1 + s)·z + s (each coordinate).

A translation alone would not do: CORAL, which matches covariances only, is blind to it."""


def _who(cls: type) -> str:
    name = getattr(cls, "name", None)
    return f"{cls.__name__} ({name!r})" if isinstance(name, str) else cls.__name__


def _fail(cls: type, message: str) -> AssertionError:
    return AssertionError(f"{_who(cls)}: {message}")


def check_contract(cls: type, interface: type) -> None:
    """The registry's contract (:func:`dadyn.plugin.contract_problems`) and the interface."""
    problems = contract_problems(cls)
    if isinstance(cls, type) and not issubclass(cls, interface):
        problems.insert(0, f"does not derive from {interface.__module__}.{interface.__qualname__}")
    if problems:
        raise _fail(cls, "breaks the plugin contract: " + "; ".join(problems))


def check_config(cls: type, config: PluginConfig | None = None) -> PluginConfig:
    """``Config`` round-trips through ``model_dump`` (Python and JSON), is frozen and forbids
    unknown keys. Returns the config checked (the defaults when ``config`` is None)."""
    config_cls = cls.Config
    try:
        cfg = config if config is not None else config_cls()
    except ValidationError as exc:
        raise _fail(cls, f"{config_cls.__name__}() has no valid defaults: {exc}") from exc
    if not isinstance(cfg, config_cls):
        raise _fail(cls, f"config is a {type(cfg).__name__}, not a {config_cls.__name__}")
    for mode in ("python", "json"):
        dumped = cfg.model_dump(mode=mode)
        try:
            again = config_cls.model_validate(dumped)
        except ValidationError as exc:
            raise _fail(
                cls,
                f"{config_cls.__name__}.model_dump(mode={mode!r}) does not validate back: {exc}",
            ) from exc
        if again != cfg:
            raise _fail(
                cls,
                f"{config_cls.__name__} does not round-trip through model_dump(mode={mode!r}): "
                f"{cfg!r} became {again!r}",
            )
    field = next(iter(config_cls.model_fields), "probe")
    try:
        setattr(cfg, field, getattr(cfg, field, None))
    except ValidationError as exc:
        if not any(e["type"] == "frozen_instance" for e in exc.errors()):
            raise _fail(cls, f"{config_cls.__name__} is not frozen: {exc}") from exc
    except (AttributeError, TypeError, ValueError) as exc:
        raise _fail(cls, f"{config_cls.__name__} is not frozen: {exc}") from exc
    else:
        raise _fail(cls, f"{config_cls.__name__} is not frozen: assigning {field!r} succeeded")
    try:
        config_cls.model_validate({**cfg.model_dump(), "__not_a_field__": 1})
    except ValidationError:
        pass
    else:
        raise _fail(cls, f"{config_cls.__name__} accepts an unknown key (set extra='forbid')")
    return cfg


def _build(cls: type, cfg: PluginConfig, seed: int, kwargs: Mapping[str, Any]) -> Any:
    torch.manual_seed(seed)
    try:
        return cls.from_config(cfg, **kwargs)
    except Exception as exc:
        raise _fail(
            cls,
            f"from_config(config, {', '.join(f'{k}=…' for k in kwargs)}) failed: "
            f"{type(exc).__name__}: {exc}",
        ) from exc


def _check_rebuilds(
    cls: type, cfg: PluginConfig, seed: int, kwargs: Mapping[str, Any], module: nn.Module
) -> tuple[nn.Module, nn.Module]:
    """A second build under ``seed`` has ``module``'s weights, and a build under another seed
    loads them. Returns (the second build, the reloaded one)."""
    other = _build(cls, cfg, seed, kwargs)
    for key, value in module.state_dict().items():
        if not torch.equal(value, other.state_dict()[key]):
            raise _fail(cls, f"is not deterministic under a seed: {key!r} differs between builds")
    restored = _build(cls, cfg, seed + 1, kwargs)
    try:
        restored.load_state_dict(module.state_dict())
    except Exception as exc:
        raise _fail(cls, f"cannot load its own state_dict: {exc}") from exc
    return other, restored


def _scalar(cls: type, value: object, what: str) -> torch.Tensor:
    if not isinstance(value, torch.Tensor):
        raise _fail(cls, f"{what} returned a {type(value).__name__}, not a torch.Tensor")
    if value.ndim != 0:
        raise _fail(cls, f"{what} returned shape {tuple(value.shape)}, not a scalar (shape ())")
    if not value.is_floating_point():
        raise _fail(cls, f"{what} returned dtype {value.dtype}, not a floating-point scalar")
    if not torch.isfinite(value):
        raise _fail(cls, f"{what} returned {value.item()}, not a finite number")
    return value


def _check_stats(cls: type, stats: object, after: str) -> None:
    """``stats`` is a dict of names to plain numbers (what the trainer and reports log)."""
    if not isinstance(stats, dict):
        raise _fail(cls, f"stats after {after} is a {type(stats).__name__}, not a dict")
    bad = {
        k: v
        for k, v in stats.items()
        if not isinstance(k, str) or isinstance(v, bool) or not isinstance(v, int | float)
    }
    if bad:
        raise _fail(
            cls,
            f"stats after {after} must map names to floats (use .item()), got {bad!r}",
        )


def _trainable(module: nn.Module) -> list[nn.Parameter]:
    return [p for p in module.parameters() if p.requires_grad]


def fit_aligner(
    aligner: Aligner,
    z_source: torch.Tensor,
    z_target: torch.Tensor,
    *,
    steps: int = 100,
    lr: float = 1e-2,
) -> None:
    """Fit an aligner's own parameters (a critic) to fixed latents, as the trainer would.

    Adam on the aligner's trainable parameters only, minimising ``forward`` at progress 1;
    the latents get no update. A no-op for an aligner without parameters.
    """
    params = _trainable(aligner)
    if not params:
        return
    opt = torch.optim.Adam(params, lr=lr)
    aligner.train()
    zs, zt = z_source.detach(), z_target.detach()
    for _ in range(steps):
        opt.zero_grad(set_to_none=True)
        loss = aligner(zs, zt, progress=1.0)
        if not loss.requires_grad:
            raise ValueError(
                f"{type(aligner).__name__} has trainable parameters, but its loss does not "
                "depend on them: nothing to fit"
            )
        loss.backward()
        opt.step()


def _check_declared(cls: type) -> None:
    """The class attributes the trainer reads: ``aligns`` a bool, ``lr_scale`` positive."""
    if not isinstance(cls.aligns, bool):
        raise _fail(cls, f"aligns is {cls.aligns!r}, not a bool")
    scale = cls.lr_scale
    if isinstance(scale, bool) or not isinstance(scale, int | float) or not scale > 0:
        raise _fail(cls, f"lr_scale is {scale!r}, not a positive number")


def _check_forward(cls: type, aligner: Aligner, a: torch.Tensor, b: torch.Tensor) -> None:
    """Scalar losses at every progress and for unequal batch sizes; ``stats`` logged."""
    _check_stats(cls, aligner.stats, "construction")
    aligner.train()
    n = a.shape[0]
    for progress in (0.0, 0.5, 1.0):
        _scalar(cls, aligner(a, b + 1.0, progress=progress), f"forward at progress {progress}")
        _check_stats(cls, aligner.stats, f"forward at progress {progress}")
    _scalar(cls, aligner(a[: n // 2], b[: n // 4] + 1.0, progress=0.5), "forward on m ≠ n")


def _check_seeded(
    cls: type,
    cfg: PluginConfig,
    seed: int,
    kwargs: Mapping[str, Any],
    aligner: Aligner,
    pair: tuple[torch.Tensor, torch.Tensor],
) -> None:
    """Builds and losses are reproducible under one seed, and the weights reload."""
    a, b = pair
    other, _ = _check_rebuilds(cls, cfg, seed, kwargs, aligner)
    values = []
    for module in (aligner, other, aligner):
        torch.manual_seed(seed)
        values.append(module(a, b + 1.0, progress=0.5).item())
    if len(set(values)) != 1:
        raise _fail(cls, f"is not deterministic under a seed: one batch gave {values}")


def _check_aligns_nothing(cls: type, aligner: Aligner, a: torch.Tensor, b: torch.Tensor) -> None:
    """An aligner declaring ``aligns = False`` returns exactly 0, attached to the graph."""
    x, y = a.clone().requires_grad_(), (b * 3.0 + 2.0).requires_grad_()
    out = _scalar(cls, aligner(x, y, progress=1.0), "forward")
    if out.item() != 0.0:
        raise _fail(cls, f"declares aligns = False but returned {out.item()}, not 0")
    if not out.requires_grad:
        raise _fail(cls, "declares aligns = False but its 0 is not attached to the graph")
    out.backward()


def _divergences(
    build: Callable[[], Aligner],
    pair: tuple[torch.Tensor, torch.Tensor],
    fit_pair: tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor] | None,
    shifts: Sequence[float],
    fit_steps: int,
) -> list[torch.Tensor]:
    """The divergence of a fresh aligner at shift 0 and at each shift, a critic fitted first
    on ``fit_pair``'s first two samples and measured on its last two."""
    out = []
    for shift in (0.0, *shifts):
        fresh = build()
        if fit_pair is None:
            xs, ys = pair[0], pair[1] * (1 + shift) + shift
        else:
            fit_a, fit_b, new_a, new_b = fit_pair
            fit_aligner(fresh, fit_a, fit_b * (1 + shift) + shift, steps=fit_steps)
            xs, ys = new_a, new_b * (1 + shift) + shift
        fresh.eval()
        with torch.no_grad():
            out.append(fresh.divergence(xs, ys))
    return out


def _check_growth(
    cls: type,
    build: Callable[[], Aligner],
    pair: tuple[torch.Tensor, torch.Tensor],
    fit_pair: tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor] | None,
    shifts: Sequence[float],
    fit_steps: int,
) -> None:
    """The divergence is ≈ 0 on one distribution and grows strictly with each shift."""
    try:
        values = _divergences(build, pair, fit_pair, shifts, fit_steps)
    except ValueError as exc:
        raise _fail(cls, str(exc)) from exc
    measured = [_scalar(cls, v, "divergence").item() for v in values]
    same, largest = measured[0], measured[-1]
    shown = ", ".join(f"{s:g}: {v:.4g}" for s, v in zip((0.0, *shifts), measured, strict=True))
    if not largest > 0 or any(v2 <= v1 for v1, v2 in itertools.pairwise(measured)):
        raise _fail(cls, f"does not grow with a shift: divergence by shift {{{shown}}}")
    if abs(same) > 0.1 * largest:
        raise _fail(
            cls,
            f"is not ≈ 0 on two samples of one distribution: {same:.4g}, more than 10% of "
            f"{largest:.4g} at shift {shifts[-1]:g} (divergence by shift {{{shown}}})",
        )


def _check_gradient(cls: type, aligner: Aligner, a: torch.Tensor, b: torch.Tensor) -> None:
    """The loss sends a finite, non-zero gradient to both batches at progress 1."""
    aligner.train()
    x, y = a.clone().requires_grad_(), (b * 2.0 + 1.0).requires_grad_()
    out = aligner(x, y, progress=1.0)
    if not out.requires_grad:
        raise _fail(
            cls,
            "sends no gradient to z_source or z_target: its loss is not attached to the graph "
            "(computed under no_grad, or detached?)",
        )
    out.backward()
    for label, t in (("z_source", x), ("z_target", y)):
        if t.grad is None:
            raise _fail(cls, f"sends no gradient to {label} (computed under no_grad, or detached?)")
        if not torch.isfinite(t.grad).all():
            raise _fail(cls, f"sends a non-finite gradient to {label}")
        if t.grad.abs().sum().item() == 0:
            raise _fail(cls, f"sends an all-zero gradient to {label} at progress 1")


def check_aligner(
    cls: type,
    config: PluginConfig | None = None,
    *,
    dim: int = 8,
    n: int = 400,
    seed: int = 0,
    n_fit: int = 4000,
    fit_steps: int = 100,
    shifts: Sequence[float] = SHIFTS,
    **kwargs: Any,
) -> None:
    """Check an aligner class against the aligner contract; raise AssertionError if broken.

    Parameters
    ----------
    cls
        The aligner class (a :class:`dadyn.models.aligner.Aligner`).
    config
        The configuration to check (default: ``cls.Config()``).
    dim, n
        Latent size (passed as ``latent_dim``) and samples per robot of the synthetic latents.
    seed
        Seed of the synthetic latents and of the aligner's construction.
    n_fit, fit_steps
        For an aligner with trainable parameters: samples per robot, and Adam steps, to fit
        them before it is measured on as many fresh samples (enough that a critic's
        overfitting stays well below the 10% tolerance of the ≈ 0 check).
    shifts
        Increasing shifts s of the target, z ↦ (1 + s)·z + s; the divergence must grow.
    **kwargs
        More keyword arguments for ``from_config``.
    """
    check_contract(cls, Aligner)
    _check_declared(cls)
    cfg = check_config(cls, config)
    kwargs = {"latent_dim": dim, **kwargs}
    gen = torch.Generator().manual_seed(seed)
    a, b = torch.randn(n, dim, generator=gen), torch.randn(n, dim, generator=gen)

    aligner = _build(cls, cfg, seed, kwargs)
    if not isinstance(aligner, Aligner):
        raise _fail(cls, f"from_config built a {type(aligner).__name__}, not an Aligner")
    _check_forward(cls, aligner, a, b)
    _check_seeded(cls, cfg, seed, kwargs, aligner, (a, b))
    if not cls.aligns:
        _check_aligns_nothing(cls, aligner, a, b)
        return
    fit_pair = None
    if _trainable(aligner):
        fit_pair = tuple(torch.randn(n_fit, dim, generator=gen) for _ in range(4))
    _check_growth(cls, lambda: _build(cls, cfg, seed, kwargs), (a, b), fit_pair, shifts, fit_steps)
    _check_gradient(cls, _build(cls, cfg, seed, kwargs), a, b)


def check_encoder(
    cls: type,
    config: PluginConfig | None = None,
    *,
    n_features: int = 6,
    window: int = 20,
    batch: int = 8,
    seed: int = 0,
    **kwargs: Any,
) -> None:
    """Check an encoder class against the encoder contract; raise AssertionError if broken.

    Built as the experiment builds it, ``from_config(config, n_features=F, window=T)``, it
    must map (B, T, F) to (B, latent_dim), encode each window independently of the rest of
    its batch (in eval mode), pass a gradient to its input and to every parameter, give the
    same weights and outputs under the same seed, and reload its own state_dict.
    """
    check_contract(cls, Encoder)
    cfg = check_config(cls, config)
    kwargs = {"n_features": n_features, "window": window, **kwargs}
    encoder = _build(cls, cfg, seed, kwargs)
    if not isinstance(encoder, Encoder):
        raise _fail(cls, f"from_config built a {type(encoder).__name__}, not an Encoder")
    d = encoder.latent_dim
    if not isinstance(d, int) or isinstance(d, bool) or d <= 0:
        raise _fail(cls, f"latent_dim is {d!r}, not a positive int")
    gen = torch.Generator().manual_seed(seed)
    x = torch.randn(batch, window, n_features, generator=gen)

    encoder.eval()
    with torch.no_grad():
        z = encoder(x)
    if not isinstance(z, torch.Tensor) or tuple(z.shape) != (batch, d):
        shape = tuple(z.shape) if isinstance(z, torch.Tensor) else type(z).__name__
        raise _fail(
            cls, f"maps {tuple(x.shape)} (B, T, F) to {shape}, expected {(batch, d)} (B, D)"
        )
    if not z.is_floating_point() or not torch.isfinite(z).all():
        raise _fail(cls, "returned non-finite or non-floating-point latents")
    with torch.no_grad():
        part = encoder(x[:3])
    if not torch.allclose(part, z[:3], atol=1e-5, rtol=1e-4):
        raise _fail(cls, "encodes a window differently depending on the rest of its batch")

    encoder.train()
    xg = x.clone().requires_grad_()
    weights = torch.randn(batch, d, generator=gen)
    (encoder(xg) * weights).sum().backward()
    if xg.grad is None or xg.grad.abs().sum().item() == 0:
        raise _fail(cls, "sends no gradient to its input windows")
    missing = [
        name
        for name, p in encoder.named_parameters()
        if p.requires_grad and (p.grad is None or p.grad.abs().sum().item() == 0)
    ]
    if missing:
        raise _fail(cls, f"parameters that get no gradient: {', '.join(missing)}")

    other, restored = _check_rebuilds(cls, cfg, seed, kwargs, encoder)
    encoder.eval()
    for module in (other, restored):
        module.eval()
        with torch.no_grad():
            if not torch.equal(module(x), encoder(x)):
                raise _fail(cls, "is not deterministic: the same weights gave other latents")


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


def check_row_set(cls: type, config: PluginConfig | None = None) -> None:
    """Check a row-set class against the row-set contract; raise AssertionError if broken.

    Built by ``from_config(config)``, ``specs()`` must return a non-empty tuple of
    :class:`~dadyn.experiment.rows.RowSpec` with distinct names, each a frozen dataclass
    whose ``predicts`` names components of (vx, vy, wz) and whose ``learns`` is a bool; the
    same specs on a second call.
    """
    import dataclasses

    from dadyn.evaluate import COMPONENTS
    from dadyn.experiment.row_set import RowSet
    from dadyn.experiment.rows import RowSpec

    check_contract(cls, RowSet)
    cfg = check_config(cls, config)
    specs = _build(cls, cfg, 0, {}).specs()
    if not isinstance(specs, tuple) or not specs:
        raise _fail(cls, f"specs() must return a non-empty tuple of RowSpec, got {specs!r}")
    for spec in specs:
        if not isinstance(spec, RowSpec):
            raise _fail(cls, f"specs() gave a {type(spec).__name__}, not a RowSpec")
        if not dataclasses.is_dataclass(spec) or not type(spec).__dataclass_params__.frozen:  # type: ignore[attr-defined]
            raise _fail(cls, f"row {spec.name!r}: {type(spec).__name__} is not a frozen dataclass")
        if not set(spec.predicts) <= set(COMPONENTS) or not spec.predicts:
            raise _fail(
                cls, f"row {spec.name!r}: predicts {spec.predicts!r}, not among {COMPONENTS}"
            )
        if not isinstance(spec.learns, bool):
            raise _fail(cls, f"row {spec.name!r}: learns must be a bool, got {spec.learns!r}")
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise _fail(cls, f"specs() names a row twice: {names}")
    if _build(cls, cfg, 0, {}).specs() != specs:
        raise _fail(cls, "specs() gave different rows on a second call")


def check_robot(cls: type, config: PluginConfig | None = None, **kwargs: Any) -> None:
    """Check a robot class against the robot contract; raise AssertionError if broken.

    Built by ``from_config(config)``, ``descriptor()`` must return a
    :class:`~dadyn.robot.RobotDescriptor` (the same one on each call) and ``recordings`` must
    be callable. Nothing is simulated or read: the recordings are checked where they are
    loaded, against the descriptor.
    """
    check_contract(cls, Robot)
    cfg = check_config(cls, config)
    robot = _build(cls, cfg, 0, kwargs)
    if not isinstance(robot, Robot):
        raise _fail(cls, f"from_config built a {type(robot).__name__}, not a Robot")
    try:
        desc = robot.descriptor()
    except Exception as exc:
        raise _fail(cls, f"descriptor() failed: {type(exc).__name__}: {exc}") from exc
    if not isinstance(desc, RobotDescriptor):
        raise _fail(
            cls, f"descriptor() returned a {type(desc).__name__}, not a dadyn.robot.RobotDescriptor"
        )
    if robot.descriptor() != desc:
        raise _fail(cls, "descriptor() returned a different descriptor on a second call")
    if not callable(robot.recordings):
        raise _fail(cls, "recordings is not callable")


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


EXECUTOR_FAILING_JOB = 2
"""The job of :func:`check_executor` that raises."""


def executor_job(x: int, delay: float) -> tuple[int, int, int]:
    """A job of :func:`check_executor`: ``x²``, the process id and the most threads any of
    torch, BLAS or OpenMP would use, after ``delay`` seconds; job :data:`EXECUTOR_FAILING_JOB`
    raises a ``ValueError`` instead."""
    import os
    import time

    from threadpoolctl import threadpool_info

    time.sleep(delay)
    if x == EXECUTOR_FAILING_JOB:
        raise ValueError(f"job {x} fails on purpose")
    pools = [int(pool["num_threads"]) for pool in threadpool_info()]
    return x * x, os.getpid(), max([torch.get_num_threads(), *pools])


def _check_outcomes(cls: type, outcomes: list[tuple[int, Any]], n: int) -> None:
    import os

    indices = sorted(i for i, _ in outcomes)
    if indices != list(range(n)):
        raise _fail(cls, f"on_done was called for jobs {indices}, not once for each of 0 … {n - 1}")
    for index, outcome in outcomes:
        if index == EXECUTOR_FAILING_JOB:
            if not (isinstance(outcome, ValueError) and "fails on purpose" in str(outcome)):
                raise _fail(
                    cls, f"the failing job reached on_done as {outcome!r}, not its ValueError"
                )
            continue
        if isinstance(outcome, BaseException):
            raise _fail(cls, f"job {index} failed: {type(outcome).__name__}: {outcome}")
        value, pid, threads = outcome
        if value != index * index:
            raise _fail(cls, f"job {index} gave {value} to on_done, the result of another job")
        if pid != os.getpid() and threads != 1:
            raise _fail(
                cls,
                f"a worker process ran job {index} on {threads} torch, BLAS or OpenMP "
                "threads, not 1",
            )


def check_executor(
    cls: type, config: PluginConfig | None = None, *, workers: int = 2, n_jobs: int = 6
) -> None:
    """Check an executor class against the executor contract; raise AssertionError if broken.

    Built by ``from_config(config, workers=workers)`` and used as a context manager, ``run``
    of :func:`executor_job` over ``n_jobs`` jobs (job 0 the slowest, so that a parallel
    executor ends it after others) must call ``on_done`` in this thread once per job with its
    own index and result, whatever order they end in; the failing job's ``ValueError`` must
    reach ``on_done`` while every other job still finishes; a job run in another process
    must have one torch, BLAS and OpenMP thread; an empty job list must call nothing; and the
    executor must run jobs again after a second ``start``.
    """
    import threading

    check_contract(cls, Executor)
    cfg = check_config(cls, config)
    executor = _build(cls, cfg, 0, {"workers": workers})
    if not isinstance(executor, Executor):
        raise _fail(cls, f"from_config built a {type(executor).__name__}, not an Executor")
    slots = executor.slots(n_jobs)
    if not (isinstance(slots, int) and 1 <= slots <= n_jobs):
        raise _fail(cls, f"slots({n_jobs}) is {slots!r}, not a count from 1 to {n_jobs}")
    jobs = [(x, 0.3 if x == 0 else 0.0) for x in range(n_jobs)]
    for _ in range(2):
        with executor:
            empty, _ = _run_jobs(executor, [])
            if empty:
                raise _fail(cls, "called on_done for an empty job list")
            outcomes, threads = _run_jobs(executor, jobs)
        _check_outcomes(cls, outcomes, n_jobs)
        if threads != {threading.get_ident()}:
            raise _fail(cls, "called on_done from another thread than run's")


def _run_jobs(executor: Executor, jobs: list[tuple[Any, ...]]) -> tuple[list[Any], set[int]]:
    """The (index, outcome) pairs ``run`` gave ``on_done``, and the threads it called from."""
    import threading

    outcomes: list[tuple[int, Any]] = []
    threads: set[int] = set()

    def on_done(index: int, outcome: Any) -> None:
        threads.add(threading.get_ident())
        outcomes.append((index, outcome))

    try:
        executor.run(executor_job, jobs, on_done)
    except Exception as exc:
        raise _fail(
            type(executor),
            f"run raised {type(exc).__name__}: {exc}; a job's exception must reach on_done",
        ) from exc
    return outcomes, threads
