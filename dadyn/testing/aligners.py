"""The aligner check: a scalar divergence, ≈ 0 on one distribution, growing with a shift."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import torch

from dadyn.models.aligner import Aligner
from dadyn.plugin import PluginConfig
from dadyn.testing.contract import (
    _build,
    _check_rebuilds,
    _check_stats,
    _fail,
    _scalar,
    _trainable,
    check_config,
    check_contract,
)

SHIFTS: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0)
"""Shifts s of the target sample in the growth check: z ↦ (1 + s)·z + s (each coordinate).

A translation alone would not do: CORAL, which matches covariances only, is blind to it."""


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
