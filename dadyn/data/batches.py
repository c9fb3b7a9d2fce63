"""Training batches drawn from several robots' windows in one gather.

The autoencoder step needs ``x_t``, ``x_{t+1}`` and ``a_t`` of every window of a mixed batch.
:class:`PairedBatches` keeps the robots' samples in one tensor, so ``x_t`` and ``x_{t+1}``
(``horizon`` samples later) come out of a single index of ``length + horizon`` samples per
window, and each window's action is averaged once for the whole run instead of per batch.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch

from dadyn.data.windows import WindowSet


def _all_actions(windows: WindowSet, chunk: int = 65536) -> torch.Tensor:
    """Every window's ``a_t`` (W × A), in chunks so the (chunk × horizon × A) gather stays small
    for long logs."""
    out = windows.actions.new_empty(len(windows), windows.actions.shape[1])
    for i in range(0, len(windows), chunk):
        idx = torch.arange(i, min(i + chunk, len(windows)))
        out[i : i + len(idx)] = windows.action(idx)
    return out


class PairedBatches:
    """Gathers ``(x_t, x_{t+1}, a_t)`` for windows of several :class:`WindowSet` s.

    Parameters
    ----------
    sets
        One window set per robot, cut with the same window length and horizon.
    """

    def __init__(self, sets: Sequence[WindowSet]) -> None:
        if not sets:
            raise ValueError("PairedBatches needs at least one window set")
        shapes = {
            (s.config.length, s.config.horizon, s.samples.shape[1], s.actions.shape[1])
            for s in sets
        }
        if len(shapes) > 1:
            raise ValueError(
                "every window set of a batch must share window length, horizon, features and "
                f"actions; got (length, horizon, features, actions) = {sorted(shapes)}"
            )
        self.length, self.horizon = sets[0].config.length, sets[0].config.horizon
        self.samples = torch.cat([s.samples for s in sets])
        offsets = torch.tensor([0, *(len(s.samples) for s in sets)]).cumsum(0)
        self.starts = [s.starts + int(off) for s, off in zip(sets, offsets, strict=False)]
        self.actions = [_all_actions(s) for s in sets]
        self._span = torch.arange(self.length + self.horizon)

    def gather(
        self, indices: Sequence[torch.Tensor]
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``x_t``, ``x_{t+1}`` (B × T × F) and ``a_t`` (B × A) of ``indices[k]`` (window
        indices into set k), stacked in set order."""
        if len(indices) != len(self.starts):
            raise ValueError(f"expected {len(self.starts)} index tensors, got {len(indices)}")
        starts = torch.cat([s[i] for s, i in zip(self.starts, indices, strict=True)])
        both = self.samples[starts[:, None] + self._span]
        action = torch.cat([a[i] for a, i in zip(self.actions, indices, strict=True)])
        return both[:, : self.length], both[:, self.horizon :], action
