"""What label-free model selection needs from a run (:mod:`dadyn.selection`), kept apart from
the run's scores: every row's predictions on the source's validation windows and on the
target's training windows, with those windows' inputs, latents and (source) labels.

Computed after every row is fitted and scored, from the fitted rows, so that nothing the table
holds depends on it.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch

from dadyn.data.windows import WindowSet
from dadyn.experiment.context import RowContext
from dadyn.experiment.rows import FittedRow
from dadyn.train import encode

MAX_SELECTION_WINDOWS = 1000
"""Windows per split kept for selection (a seeded subsample when more)."""

SELECTION_SPLITS = {"source_val": ("source", "val"), "target_train": ("target", "train")}
"""Key → (robot, split) of the windows selection scores use: labelled source validation
windows, and every target training window (its labels are never read)."""


def _subsample(ws: WindowSet, seed: int) -> WindowSet:
    if len(ws) <= MAX_SELECTION_WINDOWS:
        return ws
    gen = torch.Generator().manual_seed(seed)
    return ws.subset(torch.randperm(len(ws), generator=gen)[:MAX_SELECTION_WINDOWS].sort().values)


def input_summary(x: torch.Tensor) -> np.ndarray:
    """Windows (W × T × F) as each feature's mean and standard deviation over time (W × 2F):
    what a domain classifier or a reverse model on the inputs sees, small enough to fit
    quickly (a flattened window has T·F numbers)."""
    return torch.cat([x.mean(1), x.std(1)], 1).numpy()


def selection_inputs(
    ctx: RowContext, fitted: Mapping[str, FittedRow], scales: Mapping[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """Arrays keyed ``<split>/inputs`` (:func:`input_summary`), ``<split>/latents`` (when the run
    trained the autoencoder), ``source_val/labels`` (SI) and ``<split>/pred/<row>`` (each
    row's predictions in SI units: the heads' output × that robot's label ``scales``), for
    the splits of :data:`SELECTION_SPLITS`, at most :data:`MAX_SELECTION_WINDOWS` windows each.
    """
    out: dict[str, np.ndarray] = {}
    encoder = ctx.trained.model.encoder if ctx.trained is not None else None
    for key, (domain, split) in SELECTION_SPLITS.items():
        ws = getattr(ctx.data, domain).splits[split]
        ws = _subsample(ws.labelled() if domain == "source" else ws, ctx.config.seed)
        out[f"{key}/inputs"] = input_summary(ws.x())
        if encoder is not None:
            out[f"{key}/latents"] = encode(encoder, ws)
        if domain == "source":
            out[f"{key}/labels"] = ws.y().numpy()
        for name, row in fitted.items():
            out[f"{key}/pred/{name}"] = row.predict(ws) * scales[domain]
    return out
