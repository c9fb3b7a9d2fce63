"""The encoder check."""

from __future__ import annotations

from typing import Any

import torch

from dadyn.models.encoder import Encoder
from dadyn.plugin import PluginConfig
from dadyn.testing.contract import (
    _build,
    _check_rebuilds,
    _fail,
    check_config,
    check_contract,
)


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
