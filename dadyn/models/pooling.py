"""Max-pooling over time whose backward pass does not need PyTorch's slow index kernel.

On CPU, ``F.max_pool1d`` is fast without gradient but, when its input requires grad, it
switches to the with-indices kernel, which for the encoder's (256 × 32 × 50) activations
costs about 1.2 ms forward against 0.08 ms without indices (measured on the 2-core CPU).
:func:`max_pool1d` gives the same values and the same gradients (ties go to the first
element of a pool, as PyTorch's do) from the fast forward plus a mask.
"""

from __future__ import annotations

import torch
from torch.nn import functional as F


class _MaxPool1d(torch.autograd.Function):
    @staticmethod
    def forward(ctx, h: torch.Tensor, k: int) -> torch.Tensor:  # type: ignore[override]
        out = F.max_pool1d(h, k)
        n = out.shape[-1]
        taken = h[..., 0 : n * k : k] == out
        masks = [taken]
        for j in range(1, k - 1):
            m = (h[..., j : j + n * k : k] == out) & ~taken
            taken = taken | m
            masks.append(m)
        masks.append(~taken)
        ctx.save_for_backward(*masks)
        ctx.length = h.shape[-1]
        return out

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> tuple[torch.Tensor, None]:  # type: ignore[override]
        g = torch.stack([grad * m for m in ctx.saved_tensors], dim=-1).flatten(-2)
        rest = ctx.length - g.shape[-1]
        if rest:
            g = F.pad(g, (0, rest))
        return g, None


def max_pool1d(h: torch.Tensor, kernel: int) -> torch.Tensor:
    """Non-overlapping max-pooling over the last axis of ``h`` (B × C × L), like
    ``F.max_pool1d(h, kernel)``: a trailing remainder shorter than ``kernel`` is dropped."""
    if kernel < 1:
        raise ValueError(f"the pooling kernel must be at least 1, got {kernel}")
    if kernel == 1:
        return h
    if not (torch.is_grad_enabled() and h.requires_grad):
        return F.max_pool1d(h, kernel)
    return _MaxPool1d.apply(h, kernel)
