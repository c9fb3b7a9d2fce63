"""Conformance checks for aligner and encoder plugins, for the plugin authors' own tests.

Each check is a plain function that raises :class:`AssertionError` with a message naming the
plugin and what it got wrong, so it drops into any test runner::

    from dadyn.testing import check_aligner, check_encoder

    def test_my_aligner_conforms() -> None:
        check_aligner(MyAligner)

    def test_my_encoder_conforms() -> None:
        check_encoder(MyEncoder, n_features=22, window=50)

What an aligner must show (``shared/design.md``, "The maths, exactly"): a scalar loss, ≈ 0 for
two samples of one distribution, growing with a shift, a non-zero gradient to its inputs,
the same value under the same seed, and a Config that round-trips. "The loss goes down"
proves none of this.

Two conventions let one check serve every kind of aligner:

- An aligner whose loss is not itself a divergence (an adversarial one, whose loss is its
  discriminator's cross-entropy) defines ``divergence(z_source, z_target)``; the ≈ 0 and
  growth checks measure that instead of ``forward``. An aligner with trainable parameters
  has them fitted first (Adam on the aligner's own parameters, minimising ``forward`` as
  the trainer does) and is measured on fresh samples, so that a critic's overfitting does
  not pass for a divergence.
- An aligner that deliberately aligns nothing (the ``none`` ablation) sets the class
  attribute ``aligns = False``; it must then return exactly 0, still attached to the graph.

Aligners are built with ``latent_dim=D`` when their constructor accepts it
(:func:`build_kwargs`), as the experiment builds them.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import torch
from pydantic import ValidationError
from torch import nn

from dadyn.models.aligner import Aligner
from dadyn.models.encoder import Encoder
from dadyn.plugin import PluginConfig, accepts_kwarg, build_kwargs, contract_problems

__all__ = [
    "SHIFTS",
    "accepts_kwarg",
    "aligner_divergence",
    "build_kwargs",
    "check_aligner",
    "check_config",
    "check_contract",
    "check_encoder",
    "fit_aligner",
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


def aligner_divergence(
    aligner: Aligner, z_source: torch.Tensor, z_target: torch.Tensor
) -> torch.Tensor:
    """The aligner's divergence: ``divergence()`` where it defines one, else its loss."""
    measure = getattr(aligner, "divergence", None)
    if callable(measure):
        return measure(z_source, z_target)
    return aligner(z_source, z_target, progress=1.0)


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
        Latent size and samples per robot of the synthetic latents.
    seed
        Seed of the synthetic latents and of the aligner's construction.
    n_fit, fit_steps
        For an aligner with trainable parameters: samples per robot, and Adam steps, to fit
        them before it is measured on as many fresh samples (enough that a critic's
        overfitting stays well below the 10% tolerance of the ≈ 0 check).
    shifts
        Increasing shifts s of the target, z ↦ (1 + s)·z + s; the divergence must grow.
    **kwargs
        More keyword arguments for ``from_config`` (``latent_dim=dim`` is added when the
        constructor accepts it).
    """
    check_contract(cls, Aligner)
    cfg = check_config(cls, config)
    kwargs = {**build_kwargs(cls, latent_dim=dim), **kwargs}
    gen = torch.Generator().manual_seed(seed)
    a, b = torch.randn(n, dim, generator=gen), torch.randn(n, dim, generator=gen)

    aligner = _build(cls, cfg, seed, kwargs)
    if not isinstance(aligner, Aligner):
        raise _fail(cls, f"from_config built a {type(aligner).__name__}, not an Aligner")
    aligner.train()
    for progress in (0.0, 0.5, 1.0):
        _scalar(cls, aligner(a, b + 1.0, progress=progress), f"forward at progress {progress}")
    _scalar(cls, aligner(a[: n // 2], b[: n // 4] + 1.0, progress=0.5), "forward on m ≠ n")

    other = _build(cls, cfg, seed, kwargs)
    for key, value in aligner.state_dict().items():
        if not torch.equal(value, other.state_dict()[key]):
            raise _fail(cls, f"is not deterministic under a seed: {key!r} differs between builds")
    values = []
    for module in (aligner, other, aligner):
        torch.manual_seed(seed)
        values.append(module(a, b + 1.0, progress=0.5).item())
    if len(set(values)) != 1:
        raise _fail(cls, f"is not deterministic under a seed: one batch gave {values}")
    restored = _build(cls, cfg, seed + 1, kwargs)
    try:
        restored.load_state_dict(aligner.state_dict())
    except Exception as exc:
        raise _fail(cls, f"cannot load its own state_dict: {exc}") from exc

    if not getattr(cls, "aligns", True):
        x, y = a.clone().requires_grad_(), (b * 3.0 + 2.0).requires_grad_()
        out = _scalar(cls, aligner(x, y, progress=1.0), "forward")
        if out.item() != 0.0:
            raise _fail(cls, f"declares aligns = False but returned {out.item()}, not 0")
        if not out.requires_grad:
            raise _fail(cls, "declares aligns = False but its 0 is not attached to the graph")
        out.backward()
        return

    critic = bool(_trainable(aligner))
    if critic:
        fit_a, fit_b, new_a, new_b = (torch.randn(n_fit, dim, generator=gen) for _ in range(4))
    measured = []
    for shift in (0.0, *shifts):
        fresh = _build(cls, cfg, seed, kwargs)
        if critic:
            try:
                fit_aligner(fresh, fit_a, fit_b * (1 + shift) + shift, steps=fit_steps)
            except ValueError as exc:
                raise _fail(cls, str(exc)) from exc
            xs, ys = new_a, new_b * (1 + shift) + shift
        else:
            xs, ys = a, b * (1 + shift) + shift
        fresh.eval()
        with torch.no_grad():
            measured.append(_scalar(cls, aligner_divergence(fresh, xs, ys), "divergence").item())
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

    aligner = _build(cls, cfg, seed, kwargs)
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

    other = _build(cls, cfg, seed, kwargs)
    for key, value in encoder.state_dict().items():
        if not torch.equal(value, other.state_dict()[key]):
            raise _fail(cls, f"is not deterministic under a seed: {key!r} differs between builds")
    restored = _build(cls, cfg, seed + 1, kwargs)
    try:
        restored.load_state_dict(encoder.state_dict())
    except Exception as exc:
        raise _fail(cls, f"cannot load its own state_dict: {exc}") from exc
    encoder.eval()
    for module in (other, restored):
        module.eval()
        with torch.no_grad():
            if not torch.equal(module(x), encoder(x)):
                raise _fail(cls, "is not deterministic: the same weights gave other latents")
