"""Analysing finished cells: the mean ± std table over seeds, the paired differences against a
reference aligner, the best combination and each aligner's divergence between the robots'
test latents.

The paired differences pair each cell's score on each target test recording with the
reference aligner's cell of the same encoder, variant and seed on the same recording: the
pairs share the seed (data split, initial weights) and the recording, so the difference
isolates the compared aligner. Over those seeds × recordings pairs, the mean difference gets a
seeded percentile bootstrap 95 % CI (:func:`scipy.stats.bootstrap`) and a two-sided Wilcoxon
signed-rank test (:func:`scipy.stats.wilcoxon`; exact for up to 50 pairs without ties or zeros,
an exact sign-flip permutation test for up to 13 pairs with them).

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
from scipy import stats

from dadyn.compare.plan import FULL, Cell, cell_dir, is_ablation
from dadyn.evaluate import METRIC_COLUMNS, metric_name, present_metric_columns
from dadyn.experiment import ZERO_SHOT
from dadyn.progress import NullReporter, Reporter
from dadyn.registry import registry
from dadyn.run_folder import RunFolder

ALPHA = 0.05
"""A difference is significant when its Wilcoxon p < ALPHA and its 95 % CI excludes 0."""
CONFIDENCE = 0.95
CONFIDENCE_PCT = f"{CONFIDENCE * 100:g} %"
N_RESAMPLES = 9999
"""Bootstrap resamples per CI."""
BOOTSTRAP_SEED = 0
"""Each CI's resampling starts from this seed: the same grid gives the same CIs."""
CRITERION_METRIC = "rmse_vx"
CRITERION = (
    f"lowest mean RMSE vx on the zero-shot row ({ZERO_SHOT}: the probe fitted on source labels "
    "only, scored on the target), over the full (non-ablated) combinations, named only when "
    "its paired difference from the reference aligner with the same encoder (over seeds × "
    f"test recordings) is significantly below 0: Wilcoxon signed-rank p < {ALPHA} and a "
    f"{CONFIDENCE_PCT} bootstrap CI below 0"
)
PAIRED_TEST = (
    "paired over seeds × target test recordings against the reference aligner's cell of the "
    "same encoder, variant and seed: mean difference (aligner − reference), "
    f"{CONFIDENCE_PCT} percentile bootstrap CI ({N_RESAMPLES} resamples, seed "
    f"{BOOTSTRAP_SEED}), two-sided Wilcoxon signed-rank p; significant: p < {ALPHA} and the CI "
    "excludes 0; null with fewer than 2 pairs"
)
KEYS = ["aligner", "encoder", "variant"]
MAX_LATENTS = 1000
"""Test latents per robot in a divergence measurement (a seeded subsample when more)."""

DIVERGENCE_COLUMNS = [
    "aligner",
    "encoder",
    "variant",
    "seed",
    "measure",
    "none",
    "aligned",
    "reduced",
]
PAIR_KEYS = ["seed", "model", "recording"]
"""What a cell and its reference cell are paired on (with the encoder and variant)."""
STAT_COLUMNS = ["n_pairs", "mean_diff", "ci95_low", "ci95_high", "p_value", "significant"]
PAIRED_COLUMNS = [*KEYS, "model", "metric", "reference", *STAT_COLUMNS]


def _cell_frames(out: Path, cells: Sequence[Cell], name: str, columns: list[str]) -> pd.DataFrame:
    """Every cell's CSV ``name``, each row led by the cell's keys and seed."""
    frames = []
    for cell in cells:
        frame = pd.read_csv(cell_dir(out, cell) / name)
        frame.insert(0, "seed", cell.seed)
        for i, key in enumerate(KEYS):
            frame.insert(i, key, getattr(cell, key))
        frames.append(frame)
    if not frames:
        return pd.DataFrame(columns=[*KEYS, "seed", *columns, *METRIC_COLUMNS])
    return pd.concat(frames, ignore_index=True)


def cell_results(out: Path, cells: Sequence[Cell]) -> pd.DataFrame:
    """Every finished cell's Table I (``results.csv``), one row per cell × model."""
    return _cell_frames(out, cells, RunFolder.RESULTS_CSV, ["model"])


def recording_scores(out: Path, cells: Sequence[Cell]) -> pd.DataFrame:
    """Every finished cell's scores per target test recording (``results_per_recording.csv``),
    one row per cell × model × recording: what :func:`paired_differences` pairs."""
    return _cell_frames(out, cells, RunFolder.PER_RECORDING_CSV, ["model", "recording"])


def summary_table(out: Path, cells: Sequence[Cell]) -> pd.DataFrame:
    """Mean and sample std (ddof = 1; NaN for one seed) over seeds of every metric (against
    every yardstick the cells scored), per aligner × encoder × variant × model, in grid order
    and the cells' own row order (every row a cell has, in the order its run gave them)."""
    long = cell_results(out, cells)
    metrics = present_metric_columns(long)
    columns = [*KEYS, "model", "n_seeds"] + [f"{m}_{s}" for m in metrics for s in ("mean", "std")]
    if long.empty:
        return pd.DataFrame(columns=columns)
    long["model"] = pd.Categorical(long["model"], categories=list(dict.fromkeys(long["model"])))
    groups = long.groupby([*KEYS, "model"], sort=False, observed=True)
    stats = groups[metrics].agg(["mean", "std"])
    stats.columns = [f"{m}_{s}" for m, s in stats.columns]
    stats["n_seeds"] = groups.size()
    table = stats.reset_index()
    order = {k: i for i, k in enumerate(dict.fromkeys(map(tuple, long[KEYS].to_numpy())))}
    table["_combo"] = [order[tuple(r)] for r in table[KEYS].to_numpy()]
    table["_model"] = table["model"].cat.codes
    table = table.sort_values(["_combo", "_model"], kind="stable")
    table["model"] = table["model"].astype(str)
    return table[columns].reset_index(drop=True)


def paired_stats(
    diffs: np.ndarray, *, seed: int = BOOTSTRAP_SEED, n_resamples: int = N_RESAMPLES
) -> dict[str, Any]:
    """The :data:`STAT_COLUMNS` of paired differences: their count, mean, percentile
    bootstrap CI of the mean (seeded) and two-sided Wilcoxon signed-rank p, and whether the
    difference is significant (p < :data:`ALPHA` and the CI excludes 0).

    Fewer than 2 pairs give NaN statistics (the count kept), not significant. All-zero
    differences (identical cells) give mean 0, CI [0, 0] and p = 1, where the signed-rank
    statistic is undefined.
    """
    d = np.asarray(diffs, dtype=np.float64)
    nan = float("nan")
    if len(d) < 2:
        return dict(zip(STAT_COLUMNS, (len(d), nan, nan, nan, nan, False), strict=True))
    if np.all(d == d[0]):
        low = high = float(d[0])
    else:
        ci = stats.bootstrap(
            (d,),
            np.mean,
            n_resamples=n_resamples,
            confidence_level=CONFIDENCE,
            method="percentile",
            rng=np.random.default_rng(seed),
        ).confidence_interval
        low, high = float(ci.low), float(ci.high)
    p = 1.0 if np.all(d == 0) else float(stats.wilcoxon(d, method="auto").pvalue)
    significant = bool(p < ALPHA and (low > 0 or high < 0))
    return dict(
        zip(STAT_COLUMNS, (len(d), float(d.mean()), low, high, p, significant), strict=True)
    )


def _paired_rows(
    own: pd.DataFrame, ref: pd.DataFrame, metrics: Sequence[str], seed: int
) -> list[dict[str, Any]]:
    """One combination's stats per model × metric against its reference combination's cells."""
    merged = own.merge(
        ref[[*PAIR_KEYS, *metrics]], on=PAIR_KEYS, how="left", suffixes=("", "_ref")
    ).sort_values(["seed", "recording"], kind="stable")
    rows = []
    for model, group in merged.groupby("model", sort=False):
        for metric in metrics:
            pairs = group[[metric, f"{metric}_ref"]].dropna().to_numpy(dtype=np.float64)
            rows.append(
                {
                    "model": model,
                    "metric": metric,
                    **paired_stats(pairs[:, 0] - pairs[:, 1], seed=seed),
                }
            )
    return rows


def paired_differences(
    scores: pd.DataFrame,
    reference: str | None,
    *,
    metrics: Sequence[str] = METRIC_COLUMNS,
    seed: int = BOOTSTRAP_SEED,
) -> pd.DataFrame:
    """Every combination's paired difference from the reference aligner, per model × metric.

    Parameters
    ----------
    scores
        Scores per cell × model × recording, as :func:`recording_scores` returns them
        (columns ``aligner, encoder, variant, seed, model, recording`` and ``metrics``).
    reference
        The reference aligner (None: no rows). Each other aligner × encoder × variant whose
        encoder and variant the reference also has is paired with it on seed, model and
        recording; a score without its pair is left out.
    metrics, seed
        The score columns to compare, and the bootstrap's seed.

    Returns
    -------
    pandas.DataFrame
        :data:`PAIRED_COLUMNS`, in grid, model and ``metrics`` order.
    """
    if reference is None or scores.empty:
        return pd.DataFrame(columns=PAIRED_COLUMNS)
    combos = dict.fromkeys(map(tuple, scores[KEYS].to_numpy()))
    by_combo = {k: g for k, g in scores.groupby(KEYS, sort=False)}
    rows = []
    for aligner, encoder, variant in combos:
        ref = by_combo.get((reference, encoder, variant))
        if aligner == reference or ref is None:
            continue
        own = by_combo[(aligner, encoder, variant)]
        keys = {"aligner": aligner, "encoder": encoder, "variant": variant}
        for row in _paired_rows(own, ref, metrics, seed):
            rows.append({**keys, **row, "reference": reference})
    return pd.DataFrame(rows, columns=PAIRED_COLUMNS)


def paired_table(
    out: Path, cells: Sequence[Cell], reference: str | None, *, seed: int = BOOTSTRAP_SEED
) -> pd.DataFrame:
    """:func:`paired_differences` of the finished ``cells``' scores per test recording."""
    if reference is None:
        return pd.DataFrame(columns=PAIRED_COLUMNS)
    scores = recording_scores(out, cells)
    return paired_differences(scores, reference, metrics=present_metric_columns(scores), seed=seed)


def _nullable(value: Any) -> float | None:
    value = float(value)
    return None if math.isnan(value) else value


def _criterion_stats(paired: pd.DataFrame | None, yardstick: str = "labels") -> pd.DataFrame:
    """The paired rows of the criterion: full combinations, zero-shot row, RMSE vx against
    ``yardstick``."""
    if paired is None or paired.empty:
        return pd.DataFrame(columns=PAIRED_COLUMNS)
    mask = (
        (paired["model"] == ZERO_SHOT)
        & ~paired["variant"].map(is_ablation).astype(bool)
        & (paired["metric"] == metric_name("rmse", "vx", yardstick))
    )
    return paired[mask]


def best_combination(
    table: pd.DataFrame,
    paired: pd.DataFrame | None = None,
    reference: str | None = None,
    yardstick: str = "labels",
) -> dict[str, Any] | None:
    """The non-ablated combination (full, or at a grid point) with the lowest mean zero-shot
    RMSE vx (:data:`CRITERION`) among those significantly below the reference's at the same
    encoder and grid point (``significant``: True); when none is, the lowest of all
    (``significant``: False; None without a reference). The first in grid order on a tie;
    None when no such cell finished. ``paired`` is :func:`paired_differences`; RMSE vx is
    scored against ``yardstick`` (its figures under the ``rmse_vx_*`` keys, the yardstick
    under ``score_against``)."""
    mean_col, std_col = (f"{metric_name('rmse', 'vx', yardstick)}_{s}" for s in ("mean", "std"))
    if mean_col not in table.columns:
        return None
    rows = table[(table["model"] == ZERO_SHOT) & ~table["variant"].map(is_ablation).astype(bool)]
    if rows.empty:
        return None
    crit = _criterion_stats(paired, yardstick).set_index(KEYS)
    better = crit[crit["significant"].astype(bool) & (crit["mean_diff"] < 0)].index
    combos = list(map(tuple, rows[KEYS].to_numpy()))
    pick = rows[[combo in better for combo in combos]]
    significant: bool | None = None if reference is None else not pick.empty
    ranked = rows if pick.empty else pick
    row = ranked.loc[ranked[mean_col].idxmin()]
    std = float(row[std_col])
    key = (str(row["aligner"]), str(row["encoder"]), str(row["variant"]))
    stat = crit.loc[key] if key in crit.index else None
    return {
        "aligner": key[0],
        "encoder": key[1],
        "variant": key[2],
        "rmse_vx_mean": float(row[mean_col]),
        "rmse_vx_std": None if math.isnan(std) else std,
        "score_against": yardstick,
        "n_seeds": int(row["n_seeds"]),
        "criterion": CRITERION,
        "reference": reference,
        "significant": significant,
        "n_pairs": None if stat is None else int(stat["n_pairs"]),
        "mean_diff": None if stat is None else _nullable(stat["mean_diff"]),
        "ci95": None
        if stat is None
        else [_nullable(stat["ci95_low"]), _nullable(stat["ci95_high"])],
        "p_value": None if stat is None else _nullable(stat["p_value"]),
    }


def _at(best: dict[str, Any]) -> str:
    variant = best.get("variant", FULL)
    return "" if variant in (None, FULL) else f" at {variant}"


def best_line(best: dict[str, Any] | None) -> str:
    """One sentence naming the best combination, or saying that none is significantly better
    than the reference, with the criterion."""
    if best is None:
        return "no finished combination to rank"
    reference = best.get("reference")
    if reference is not None and not best.get("significant"):
        return (
            f"best on the zero-shot row ({ZERO_SHOT}, RMSE vx against the "
            f"{best.get('score_against', 'labels')}, ablations excluded): no "
            f"significant difference from {reference}; no combination's paired RMSE vx is "
            f"significantly lower (Wilcoxon p < {ALPHA} and {CONFIDENCE_PCT} CI below 0)"
        )
    spread = "" if best["rmse_vx_std"] is None else f" ± {best['rmse_vx_std']:.4f}"
    against = best.get("score_against", "labels")
    line = (
        f"best on the zero-shot row ({ZERO_SHOT}, lowest mean RMSE vx against the {against} over "
        f"{best['n_seeds']} seed(s), ablations excluded): aligner {best['aligner']}, "
        f"encoder {best['encoder']}{_at(best)}, RMSE vx {best['rmse_vx_mean']:.4f}{spread} m/s"
    )
    if reference is None:
        return line + "; not tested for significance (no reference aligner in the grid)"
    low, high = best["ci95"]
    return (
        f"{line}, significantly below {reference}: paired difference {best['mean_diff']:+.4f} "
        f"m/s, {CONFIDENCE_PCT} CI [{low:+.4f}, {high:+.4f}], Wilcoxon p = "
        f"{best['p_value']:.3g} over {best['n_pairs']} pairs"
    )


def _latents(out: Path, cell: Cell) -> tuple[np.ndarray, np.ndarray]:
    with np.load(RunFolder(cell_dir(out, cell)).embeddings) as npz:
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
    """(aligned cell, its ``none`` cell of the same encoder, variant and seed) for every
    non-ablated cell of an aligner that aligns."""
    index = {(c.aligner, c.encoder, c.variant, c.seed): c for c in cells if not c.ablated}
    pairs = []
    for c in cells:
        ref = index.get(("none", c.encoder, c.variant, c.seed))
        aligns = registry("aligners").load(c.aligner).aligns  # type: ignore[attr-defined]
        if not c.ablated and ref is not None and c is not ref and aligns:
            pairs.append((c, ref))
    return pairs


def divergence_table(
    out: Path, cells: Sequence[Cell], *, reporter: Reporter | None = None
) -> pd.DataFrame:
    """For every non-ablated cell of an aligner that aligns, its own divergence on the test
    latents of the ``none`` cell (same encoder, variant and seed) and on its own; empty without
    ``none``."""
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
                "variant": cell.variant,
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
