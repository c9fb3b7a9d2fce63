"""The rule for missing sensor values, shared by the streaming and the batch estimate.

A sample with a non-finite value is *held*: each missing value is replaced by that column's
last finite value, for up to ``max_gap`` consecutive such samples. A sample beyond that (or one
with no earlier value to hold) is *invalid*; an estimate is given only once every sample of the
window is valid, i.e. ``window`` valid samples in a row have arrived since the last invalid one.
The estimate is therefore never computed from NaN, and is absent rather than made up.
"""

from __future__ import annotations

import numpy as np

DEFAULT_MAX_GAP = 5
"""Samples a value is held for by default (0.1 s at 50 Hz)."""


class GapRule:
    """Applies the rule above, one sample at a time."""

    def __init__(self, n_columns: int, window: int, max_gap: int = DEFAULT_MAX_GAP) -> None:
        if max_gap < 0:
            raise ValueError(f"max_gap must be at least 0 samples, got {max_gap}")
        self.window = window
        self.max_gap = max_gap
        self.last = np.full(n_columns, np.nan)
        self.gap = 0
        self.clean = 0

    def reset(self) -> None:
        """Forget every sample seen."""
        self.last[:] = np.nan
        self.gap = 0
        self.clean = 0

    def step(self, row: np.ndarray) -> tuple[np.ndarray, bool]:
        """The sample to buffer (held values filled in) and whether a window ending at it
        may be estimated."""
        finite = np.isfinite(row)
        if finite.all():
            self.gap = 0
            self.last = row.copy()
            self.clean += 1
            return row, self.clean >= self.window
        self.gap += 1
        filled = np.where(finite, row, self.last)
        self.last = filled
        if self.gap > self.max_gap or not np.isfinite(filled).all():
            self.clean = 0
        else:
            self.clean += 1
        return filled, self.clean >= self.window


def apply_gap_rule(
    samples: np.ndarray, window: int, max_gap: int = DEFAULT_MAX_GAP
) -> tuple[np.ndarray, np.ndarray]:
    """The rule over a whole (N, C) recording: the filled samples and, per sample, whether
    the window ending there may be estimated."""
    rule = GapRule(samples.shape[1], window, max_gap)
    filled = np.empty_like(samples, dtype=np.float64)
    ready = np.zeros(len(samples), dtype=bool)
    for i, row in enumerate(np.asarray(samples, np.float64)):
        filled[i], ready[i] = rule.step(row)
    return filled, ready
