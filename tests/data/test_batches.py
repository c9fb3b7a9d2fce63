"""One gather of x_t, x_{t+1} and a_t against the window set's own accessors."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from dadyn.data.batches import PairedBatches, _all_actions
from dadyn.data.windows import WindowConfig, WindowSet, make_window_set


def _set(seed: int, n: int, *, domain: int, config: WindowConfig) -> WindowSet:
    rng = np.random.default_rng(seed)
    lengths = [n, n + 7]
    return make_window_set(
        [rng.normal(size=(k, 6)) for k in lengths],
        [rng.normal(size=(k, 3)) for k in lengths],
        [f"r{seed}-0", f"r{seed}-1"],
        action_columns=slice(3, 6),
        domain=domain,
        config=config,
    )


def test_gather_equals_the_per_set_accessors() -> None:
    config = WindowConfig(length=8, stride=3, horizon=2)
    a, b = _set(0, 60, domain=0, config=config), _set(1, 45, domain=1, config=config)
    batches = PairedBatches([a, b])
    ia = torch.tensor([0, len(a) - 1, 5, 5])
    ib = torch.tensor([len(b) - 1, 0, 3])
    x, x_next, action = batches.gather([ia, ib])
    assert torch.equal(x, torch.cat([a.x(ia), b.x(ib)]))
    assert torch.equal(x_next, torch.cat([a.x_next(ia), b.x_next(ib)]))
    assert torch.allclose(action, torch.cat([a.action(ia), b.action(ib)]), rtol=0, atol=1e-7)
    assert x.shape == (7, 8, 6) and action.shape == (7, 3)


def test_refuses_sets_of_different_shape_and_a_wrong_index_count() -> None:
    a = _set(0, 60, domain=0, config=WindowConfig(length=8, stride=3, horizon=2))
    b = _set(1, 60, domain=1, config=WindowConfig(length=8, stride=3, horizon=4))
    with pytest.raises(ValueError, match=r"\(8, 2, 6, 3\), \(8, 4, 6, 3\)"):
        PairedBatches([a, b])
    with pytest.raises(ValueError, match="expected 1 index tensors, got 2"):
        PairedBatches([a]).gather([torch.tensor([0]), torch.tensor([0])])
    with pytest.raises(ValueError, match="at least one window set"):
        PairedBatches([])


def test_actions_are_the_same_in_chunks() -> None:
    ws = _set(2, 90, domain=0, config=WindowConfig(length=8, stride=1, horizon=3))
    assert torch.allclose(_all_actions(ws, chunk=7), ws.action(), rtol=0, atol=1e-7)
