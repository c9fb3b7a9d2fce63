"""The fast max-pool against PyTorch's own, values and gradients."""

from __future__ import annotations

import pytest
import torch
from torch.nn import functional as F

from dadyn.models.pooling import max_pool1d


@pytest.mark.parametrize(("kernel", "length"), [(2, 50), (2, 51), (3, 50), (4, 9), (5, 5)])
def test_values_and_gradients_match_torch_with_ties(kernel: int, length: int) -> None:
    g = torch.Generator().manual_seed(kernel * 100 + length)
    h = torch.randint(-2, 3, (3, 4, length), generator=g).float().requires_grad_()
    grad_out = torch.randn(3, 4, length // kernel, generator=g)
    want = F.max_pool1d(h, kernel)
    (want_grad,) = torch.autograd.grad(want, h, grad_out)
    got = max_pool1d(h, kernel)
    (got_grad,) = torch.autograd.grad(got, h, grad_out)
    assert torch.equal(got, want)
    assert torch.equal(got_grad, want_grad)
    pools = h.detach()[..., : length // kernel * kernel].unflatten(-1, (-1, kernel))
    assert int((pools == want.detach().unsqueeze(-1)).sum(-1).gt(1).sum()) > 0, "no ties drawn"


def test_gradient_against_finite_differences() -> None:
    h = torch.randn(2, 3, 12, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    assert torch.autograd.gradcheck(lambda t: max_pool1d(t, 3), (h.requires_grad_(),))


def test_pool_then_relu_equals_relu_then_pool() -> None:
    h = torch.randn(8, 32, 50, generator=torch.Generator().manual_seed(1), requires_grad=True)
    grad_out = torch.randn(8, 32, 25, generator=torch.Generator().manual_seed(2))
    want = F.max_pool1d(torch.relu(h), 2)
    (want_grad,) = torch.autograd.grad(want, h, grad_out)
    got = torch.relu(max_pool1d(h, 2))
    (got_grad,) = torch.autograd.grad(got, h, grad_out)
    assert torch.equal(got, want)
    assert torch.equal(got_grad, want_grad)


def test_without_gradient_and_kernel_one() -> None:
    h = torch.randn(2, 3, 10)
    assert torch.equal(max_pool1d(h, 2), F.max_pool1d(h, 2))
    assert max_pool1d(h, 1) is h
    with pytest.raises(ValueError, match="at least 1, got 0"):
        max_pool1d(h, 0)
