"""Analysing finished cells: the mean ± std table over seeds, the best combination and each
aligner's divergence between the robots' test latents.

The divergence is the aligner's own measure (:meth:`Aligner.measure`, named by
:meth:`Aligner.measure_name`), taken on the ``none`` cell of the same encoder and seed and on
the aligner's own cell, for every aligner whose class says it ``aligns``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from dadyn.compare.plan import FULL, Cell, cell_dir
from dadyn.evaluate import METRIC_COLUMNS
from dadyn.experiment import MODELS, ZERO_SHOT
from dadyn.progress import NullReporter, Reporter
from dadyn.registry import registry

CRITERION = (
    f"lowest mean RMSE vx on the zero-shot row ({ZERO_SHOT}: the probe fitted on source labels "
    "only, scored on the target), over the full (non-ablated) combinations"
)
KEYS = ["aligner", "encoder", "variant"]
MAX_LATENTS = 1000
"""Test latents per robot in a divergence measurement (a seeded subsample when more)."""

DIVERGENCE_COLUMNS = ["aligner", "encoder", "seed", "measure", "none", "aligned", "reduced"]


def cell_results(out: Path, cells: Sequence[Cell]) -> pd.DataFrame:
    """Every finished cell's Table I (``results.csv``), one row per cell × model."""
    frames = []
    for cell in cells:
        frame = pd.read_csv(cell_dir(out, cell) / "results.csv")
        frame.insert(0, "seed", cell.seed)
        for i, key in enumerate(KEYS):
            frame.insert(i, key, getattr(cell, key))
        frames.append(frame)
    if not frames:
        return pd.DataFrame(columns=[*KEYS, "seed", "model", *METRIC_COLUMNS])
    return pd.concat(frames, ignore_index=True)


def summary_table(out: Path, cells: Sequence[Cell]) -> pd.DataFrame:
    """Mean and sample std (ddof = 1; NaN for one seed) over seeds of every metric, per
    aligner × encoder × variant × model, in grid and Table I order."""
    long = cell_results(out, cells)
    columns = [*KEYS, "model", "n_seeds"] + [
        f"{m}_{s}" for m in METRIC_COLUMNS for s in ("mean", "std")
    ]
    if long.empty:
        return pd.DataFrame(columns=columns)
    long["model"] = pd.Categorical(long["model"], categories=list(MODELS))
    groups = long.groupby([*KEYS, "model"], sort=False, observed=True)
    stats = groups[METRIC_COLUMNS].agg(["mean", "std"])
    stats.columns = [f"{m}_{s}" for m, s in stats.columns]
    stats["n_seeds"] = groups.size()
    table = stats.reset_index()
    order = {k: i for i, k in enumerate(dict.fromkeys(map(tuple, long[KEYS].to_numpy())))}
    table["_combo"] = [order[tuple(r)] for r in table[KEYS].to_numpy()]
    table["_model"] = table["model"].cat.codes
    table = table.sort_values(["_combo", "_model"], kind="stable")
    table["model"] = table["model"].astype(str)
    return table[columns].reset_index(drop=True)


def best_combination(table: pd.DataFrame) -> dict[str, Any] | None:
    """The full combination with the lowest mean zero-shot RMSE vx (:data:`CRITERION`);
    the first in grid order on a tie. None when no full cell finished."""
    rows = table[(table["model"] == ZERO_SHOT) & (table["variant"] == FULL)]
    if rows.empty:
        return None
    row = rows.loc[rows["rmse_vx_mean"].idxmin()]
    std = float(row["rmse_vx_std"])
    return {
        "aligner": str(row["aligner"]),
        "encoder": str(row["encoder"]),
        "rmse_vx_mean": float(row["rmse_vx_mean"]),
        "rmse_vx_std": None if math.isnan(std) else std,
        "n_seeds": int(row["n_seeds"]),
        "criterion": CRITERION,
    }


def best_line(best: dict[str, Any] | None) -> str:
    """One sentence naming the best combination and the criterion."""
    if best is None:
        return "no finished combination to rank"
    spread = "" if best["rmse_vx_std"] is None else f" ± {best['rmse_vx_std']:.4f}"
    return (
        f"best on the zero-shot row ({ZERO_SHOT}, lowest mean RMSE vx over "
        f"{best['n_seeds']} seed(s), ablations excluded): aligner {best['aligner']}, "
        f"encoder {best['encoder']}, RMSE vx {best['rmse_vx_mean']:.4f}{spread} m/s"
    )


def _latents(out: Path, cell: Cell) -> tuple[np.ndarray, np.ndarray]:
    with np.load(cell_dir(out, cell) / "embeddings.npz") as npz:
        zs, zt = npz["latents_source"], npz["latents_target"]
    rng = np.random.default_rng(cell.seed)
    if len(zs) > MAX_LATENTS:
        zs = zs[np.sort(rng.choice(len(zs), MAX_LATENTS, replace=False))]
    if len(zt) > MAX_LATENTS:
        zt = zt[np.sort(rng.choice(len(zt), MAX_LATENTS, replace=False))]
    return zs.astype(np.float64), zt.astype(np.float64)


def aligner_measure(
    cell: Cell, latent_dim: int
) -> tuple[str, Callable[[np.ndarray, np.ndarray], float]]:
    """The cell's aligner's own divergence between two latent sets (:meth:`Aligner.measure`),
    as (its name, a function of two latent arrays)."""
    aligner = registry("aligners").create(
        cell.config.aligner.name, cell.config.aligner.params, latent_dim=latent_dim
    )

    def measure(zs: np.ndarray, zt: np.ndarray) -> float:
        return aligner.measure(zs, zt, seed=cell.seed)

    return aligner.measure_name(), measure


def _divergence_pairs(cells: Sequence[Cell]) -> list[tuple[Cell, Cell]]:
    """(aligned cell, its ``none`` cell) for every full cell of an aligner that aligns."""
    index = {(c.aligner, c.encoder, c.seed): c for c in cells if c.variant == FULL}
    pairs = []
    for c in cells:
        ref = index.get(("none", c.encoder, c.seed))
        aligns = registry("aligners").load(c.aligner).aligns  # type: ignore[attr-defined]
        if c.variant == FULL and ref is not None and c is not ref and aligns:
            pairs.append((c, ref))
    return pairs


def divergence_table(
    out: Path, cells: Sequence[Cell], *, reporter: Reporter | None = None
) -> pd.DataFrame:
    """For every full cell of an aligner that aligns, its own divergence on the test latents
    of the ``none`` cell (same encoder and seed) and on its own; empty without ``none``."""
    reporter = reporter or NullReporter()
    pairs = _divergence_pairs(cells)
    reporter.start("divergence", len(pairs))
    rows = []
    for cell, ref in pairs:
        zs, zt = _latents(out, cell)
        rs, rt = _latents(out, ref)
        measure_name, measure = aligner_measure(cell, zs.shape[1])
        before, after = measure(rs, rt), measure(zs, zt)
        rows.append(
            {
                "aligner": cell.aligner,
                "encoder": cell.encoder,
                "seed": cell.seed,
                "measure": measure_name,
                "none": before,
                "aligned": after,
                "reduced": bool(after < before),
            }
        )
        reporter.advance("divergence", {"none": before, cell.aligner: after})
    reporter.end("divergence")
    return pd.DataFrame(rows, columns=DIVERGENCE_COLUMNS)
