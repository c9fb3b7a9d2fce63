"""``Estimator``: an exported model fed one sensor sample at a time, on board.

``Estimator.load(FILE)`` opens an ONNX (onnxruntime) or TorchScript (torch) export;
``update(sample)`` takes one canonical sample at the model's sample rate, keeps the last
``window_length`` samples in a ring buffer and returns the body velocity of the window ending
at it, or ``None`` while no full window of valid samples is there (the NaN rule of
:mod:`dadyn.export.gaps`). ``estimate(samples)`` gives the same numbers for a whole recording
at once.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dadyn.export.backends import Backend, load_backend
from dadyn.export.errors import InputMismatchError
from dadyn.export.gaps import DEFAULT_MAX_GAP, GapRule, apply_gap_rule
from dadyn.export.metadata import ExportMeta

if TYPE_CHECKING:
    import pandas as pd


@dataclass(frozen=True, slots=True)
class Velocity:
    """A body-frame velocity estimate: ``vx``, ``vy`` [m/s] and ``wz`` [rad/s], with their
    predictive standard deviations where the exported row gives a variance (None otherwise)."""

    vx: float
    vy: float
    wz: float
    std_vx: float | None = None
    std_vy: float | None = None
    std_wz: float | None = None


class Estimator:
    """An exported velocity model with a ring buffer of raw samples.

    Parameters
    ----------
    backend
        The loaded export (:func:`dadyn.export.backends.load_backend`).
    max_gap
        Consecutive samples a missing value is held for before estimates stop.
    """

    def __init__(self, backend: Backend, *, max_gap: int = DEFAULT_MAX_GAP) -> None:
        self.backend = backend
        self.meta: ExportMeta = backend.meta
        self.columns: list[str] = list(self.meta.input_columns)
        self.window_length = self.meta.window_length
        self.sample_rate = self.meta.sample_rate
        self.max_gap = max_gap
        self._rule = GapRule(len(self.columns), self.window_length, max_gap)
        self._buffer = np.zeros((2 * self.window_length, len(self.columns)))
        self._pos = 0

    @classmethod
    def load(
        cls, path: Path | str, *, max_gap: int = DEFAULT_MAX_GAP, threads: int = 1
    ) -> Estimator:
        """Open the export at ``path`` (``threads``: onnxruntime intra-op threads).

        Raises
        ------
        NotAnExportError
            ``path`` is not a dadyn export, or its ``FILE.json`` disagrees with the graph.
        """
        backend, _ = load_backend(path, threads=threads)
        return cls(backend, max_gap=max_gap)

    def reset(self) -> None:
        """Empty the buffer (e.g. after the robot was restarted)."""
        self._rule.reset()
        self._pos = 0

    def sample_row(self, sample: Mapping[str, float] | Sequence[float] | np.ndarray) -> np.ndarray:
        """One sample as a float64 row in the model's column order.

        Raises
        ------
        InputMismatchError
            A mapping lacks a column the model reads, or a row has the wrong length.
        """
        if isinstance(sample, Mapping):
            try:
                return np.array([sample[c] for c in self.columns], dtype=np.float64)
            except KeyError:
                missing = [c for c in self.columns if c not in sample]
                raise InputMismatchError(
                    f"sample lacks column(s) {', '.join(missing)} that the model reads"
                ) from None
        row = np.asarray(sample, dtype=np.float64)
        if row.shape != (len(self.columns),):
            raise InputMismatchError(
                f"sample has shape {row.shape}; the model reads {len(self.columns)} values "
                f"in this order: {', '.join(self.columns)}"
            )
        return row

    def update(self, sample: Mapping[str, float] | Sequence[float] | np.ndarray) -> Velocity | None:
        """Add one sample; the estimate for the window ending at it, or ``None``."""
        filled, ready = self._rule.step(self.sample_row(sample))
        t, pos = self.window_length, self._pos
        self._buffer[pos] = filled
        self._buffer[pos + t] = filled
        self._pos = pos = (pos + 1) % t
        if not ready:
            return None
        values = self.backend.run(self._buffer[None, pos : pos + t])[0].tolist()
        if not all(math.isfinite(v) for v in values):
            return None
        return Velocity(*values)

    def estimate(
        self, samples: np.ndarray | pd.DataFrame, *, batch: int = 4096, robot: str | None = None
    ) -> np.ndarray:
        """(N, 3) estimates for an (N, C) recording (N, 6 with ``std_*`` for a row that gives
        a variance), NaN where ``update`` gives ``None``.

        A canonical table (a ``DataFrame``) first gets ``recordings validate``'s checks
        against the model's robot, or ``robot`` (:func:`dadyn.export.checks.check_table`)."""
        if hasattr(samples, "columns"):
            from dadyn.export.checks import check_table

            check_table(samples, self.meta, robot=robot)
            samples = samples[self.columns]
        samples = np.asarray(samples, dtype=np.float64)
        if samples.ndim != 2 or samples.shape[1] != len(self.columns):
            raise InputMismatchError(
                f"samples have shape {samples.shape}; the model reads (N, {len(self.columns)})"
            )
        if len(samples) < self.window_length:
            raise InputMismatchError(
                f"{len(samples)} samples, fewer than the model's window of "
                f"{self.window_length} samples ({self.window_length / self.sample_rate:g} s); "
                "give a longer recording"
            )
        filled, ready = apply_gap_rule(samples, self.window_length, self.max_gap)
        out = np.full((len(samples), len(self.meta.output_columns)), np.nan, dtype=np.float32)
        ends = np.flatnonzero(ready)
        views = np.lib.stride_tricks.sliding_window_view(filled, self.window_length, axis=0)
        for i in range(0, len(ends), batch):
            idx = ends[i : i + batch]
            windows = np.ascontiguousarray(views[idx - self.window_length + 1].transpose(0, 2, 1))
            out[idx] = self.backend.run(windows)
        out[~np.isfinite(out).all(axis=1)] = np.nan
        return out
