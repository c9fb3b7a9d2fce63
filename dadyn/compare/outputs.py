"""A comparison's outputs: ``compare.md``, ``compare.png`` / ``compare.svg``, ``compare.json``,
``compare.csv``, ``paired.csv`` and ``divergence.csv``, from the analysed tables
(:mod:`dadyn.compare.analyse`)."""

from __future__ import annotations

import io
import json
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from dadyn.atomic import atomic_write_bytes, atomic_write_text
from dadyn.compare.analyse import (
    ALPHA,
    CONFIDENCE_PCT,
    CRITERION,
    KEYS,
    PAIRED_COLUMNS,
    PAIRED_TEST,
    ZERO_SHOT,
    best_line,
)
from dadyn.compare.plan import FULL, Cell
from dadyn.compare.sensitivity import sensitivity_metrics
from dadyn.evaluate import COMPONENTS, metric_columns, metric_name
from dadyn.execution.grid import CELLS_DIR
from dadyn.report.tables import HEADERS, YARDSTICK_NAMES

if TYPE_CHECKING:
    from dadyn.compare.execute import CellStatus

_UNSAFE_NAME = re.compile(r"[^A-Za-z0-9._=+-]")


def _fmt(mean: float, std: float, digits: int = 4) -> str:
    if math.isnan(std):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def _divergence_lines(divergence: pd.DataFrame) -> list[str]:
    """The markdown section's body: one row per aligner × encoder × measure."""
    if divergence.empty:
        return ["(needs the `none` aligner in the grid)"]
    lines = [
        "Each aligner's own measure on the `none` cell's latents and on its own "
        "(mean ± std over seeds; lower is more aligned).",
        "",
        "| aligner | encoder | variant | measure | none | aligned | reduced in |",
        "|---|---|---|---|---:|---:|---:|",
    ]
    groups = divergence.groupby(["aligner", "encoder", "variant", "measure"], sort=False)
    for (a, e, v, m), g in groups:
        lines.append(
            f"| {a} | {e} | {v} | {m} | {_fmt(g['none'].mean(), g['none'].std())} | "
            f"{_fmt(g['aligned'].mean(), g['aligned'].std())} | "
            f"{int(g['reduced'].sum())} of {len(g)} seeds |"
        )
    return lines


def paired_text(row: Mapping[str, Any]) -> str:
    """A paired difference as ``+0.0012 [-0.0003, +0.0025], p 0.31``; ``n/a`` with fewer
    than 2 pairs."""
    if int(row["n_pairs"]) < 2:
        return "n/a"
    return (
        f"{row['mean_diff']:+.4f} [{row['ci95_low']:+.4f}, {row['ci95_high']:+.4f}], "
        f"p {row['p_value']:.3g}"
    )


def _paired_md(row: Mapping[str, Any]) -> str:
    text = paired_text(row)
    return f"**{text}**" if row["significant"] else text


PAIRED_MD_METRICS = ("rmse_vx", "rmse_vy", "rmse_wz")
"""The metrics of the markdown's paired table (``paired.csv`` holds every metric)."""


def _paired_lines(
    paired: pd.DataFrame, reference: str | None, yardstick: str = "labels"
) -> list[str]:
    """The markdown's paired section body: one row per combination × model, one column per
    RMSE component."""
    if reference is None:
        return ["(needs a reference aligner: `none` in the grid, or `--reference NAME`)"]
    if paired.empty:
        return [f"(no combination shares its encoder and variant with {reference}'s cells)"]
    metrics = sensitivity_metrics(yardstick)
    lines = [
        f"Paired difference from `{reference}` (aligner − {reference}; negative: lower error), "
        f"over seeds × target test recordings: mean [{CONFIDENCE_PCT} bootstrap CI], "
        f"Wilcoxon signed-rank p. **Bold**: significant (p < {ALPHA} and the CI excludes 0). "
        "MAE: `paired.csv`.",
        "",
        "| aligner | encoder | variant | model | pairs | "
        + " | ".join(HEADERS[m] for m in metrics)
        + " |",
        "|---|---|---|---|---:|" + "---:|" * len(metrics),
    ]
    short = []
    for (a, e, v, model), g in paired.groupby([*KEYS, "model"], sort=False):
        by_metric = {r["metric"]: r for r in g.to_dict("records")}
        n = int(g["n_pairs"].min())
        if n < 2:
            short.append(f"{a}/{e}/{v}/{model}")
        cells = [_paired_md(by_metric[m]) if m in by_metric else "" for m in metrics]
        lines.append(f"| {a} | {e} | {v} | {model} | {n} | " + " | ".join(cells) + " |")
    if short:
        lines += ["", f"n/a: fewer than 2 pairs, no statistics ({', '.join(short)})."]
    return lines


def markdown_report(
    table: pd.DataFrame,
    best: dict[str, Any] | None,
    divergence: pd.DataFrame,
    n_seeds: int,
    paired: pd.DataFrame | None = None,
    sensitivity: pd.DataFrame | None = None,
    yardstick: str = "labels",
) -> str:
    """``compare.md``: the table as mean ± std against ``yardstick``, the best combination,
    the paired differences from the reference (``best["reference"]``), the divergences, and
    each swept key's sensitivity table when the grid sweeps any."""
    metrics = metric_columns(yardstick)
    head = (
        "| aligner | encoder | variant | model | " + " | ".join(HEADERS[c] for c in metrics) + " |"
    )
    lines = [
        "# Aligner × encoder comparison",
        "",
        f"Mean ± sample std (ddof = 1) over {n_seeds} seed(s) of RMSE and MAE on the target's "
        f"test recordings against the {YARDSTICK_NAMES[yardstick]} (m/s for vx, vy; rad/s for "
        "wz; compare.csv has every yardstick the cells scored). Variants: full (as configured), "
        "no_dyn (λ_dyn = 0), no_align (λ_align = 0), and each grid point's key=value.",
        "",
        best_line(best) + ".",
        "",
        head,
        "|---|---|---|---|" + "---:|" * len(metrics),
    ]
    for _, r in table.iterrows():
        cells = [_fmt(r[f"{m}_mean"], r[f"{m}_std"]) for m in metrics]
        lines.append(
            f"| {r['aligner']} | {r['encoder']} | {r['variant']} | {r['model']} | "
            + " | ".join(cells)
            + " |"
        )
    reference = None if best is None else best.get("reference")
    lines += ["", "## Paired differences from the reference aligner", ""]
    lines += _paired_lines(
        pd.DataFrame(columns=PAIRED_COLUMNS) if paired is None else paired, reference, yardstick
    )
    lines += ["", "## Divergence between the robots' test latents", ""]
    lines += _divergence_lines(divergence)
    if sensitivity is not None and not sensitivity.empty:
        lines += ["", "## Sensitivity to the swept keys", ""]
        lines += sensitivity_lines(sensitivity, metric_name("rmse", "vx", yardstick))
    return "\n".join(lines) + "\n"


def plot(table: pd.DataFrame, yardstick: str = "labels") -> dict[str, bytes]:
    """The zero-shot row's RMSE of vx, vy and wz against ``yardstick`` per combination, mean
    with std bars, as PNG and SVG bytes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = table[table["model"] == ZERO_SHOT]
    labels = [
        f"{r['aligner']}/{r['encoder']}" + ("" if r["variant"] == FULL else f"\n{r['variant']}")
        for _, r in rows.iterrows()
    ]
    width = len(COMPONENTS) * max(2.5, 0.5 * len(rows) + 1.0)
    fig = Figure(figsize=(width, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(COMPONENTS), squeeze=False)[0]
    x = np.arange(len(rows))
    for ax, comp, colour in zip(axes, COMPONENTS, ("C0", "C1", "C2"), strict=True):
        col = metric_name("rmse", comp, yardstick)
        mean = rows[f"{col}_mean"].to_numpy(dtype=float)
        std = np.nan_to_num(rows[f"{col}_std"].to_numpy(dtype=float))
        ax.bar(x, mean, yerr=std, capsize=3, color=colour)
        ax.set_xticks(x, labels, rotation=45, ha="right", fontsize=8)
        unit = "rad/s" if comp == "wz" else "m/s"
        ax.set_title(f"RMSE {comp}")
        ax.set_ylabel(unit)
    fig.suptitle(
        f"{ZERO_SHOT} (zero-shot on the target) against the {YARDSTICK_NAMES[yardstick]}, "
        "mean ± std over seeds"
    )
    return _figure_bytes(fig, dpi=120)


def _figure_bytes(fig: Any, dpi: int) -> dict[str, bytes]:
    """A matplotlib figure as PNG and SVG bytes."""
    out: dict[str, bytes] = {}
    for fmt in ("png", "svg"):
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=dpi)
        out[fmt] = buf.getvalue()
    return out


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, np.generic):
        return _json_safe(value.item())
    return value


def _rows_with_paired(
    table: pd.DataFrame, paired: pd.DataFrame, reference: str | None
) -> list[dict[str, Any]]:
    """The table's rows (NaN as null); a non-reference row with paired differences also
    carries, per metric, ``ci95`` ([low, high]), ``p_vs_<reference>``,
    ``mean_diff_vs_<reference>`` and ``significant_vs_<reference>``."""
    index: dict[tuple[str, ...], list[dict[str, Any]]] = {}
    for r in paired.to_dict("records"):
        index.setdefault((r["aligner"], r["encoder"], r["variant"], r["model"]), []).append(r)
    rows = []
    for r in table.to_dict("records"):
        row = {k: _json_safe(v) for k, v in r.items()}
        stats = index.get((r["aligner"], r["encoder"], r["variant"], r["model"]))
        if reference is not None and r["aligner"] != reference and stats:
            row["ci95"] = {
                s["metric"]: [_json_safe(s["ci95_low"]), _json_safe(s["ci95_high"])] for s in stats
            }
            for key, column in (("p", "p_value"), ("mean_diff", "mean_diff")):
                row[f"{key}_vs_{reference}"] = {s["metric"]: _json_safe(s[column]) for s in stats}
            row[f"significant_vs_{reference}"] = {
                s["metric"]: bool(s["significant"]) for s in stats
            }
        rows.append(row)
    return rows


def json_payload(
    cells: Sequence[Cell],
    status: Mapping[str, CellStatus],
    table: pd.DataFrame,
    best: dict[str, Any] | None,
    divergence: pd.DataFrame,
    paired: pd.DataFrame | None = None,
    yardstick: str = "labels",
) -> dict[str, Any]:
    """``compare.json``: the yardstick ranked on, the criterion and best combination, the
    table's rows (with their paired differences from the reference), every cell with its
    status and folder, the
    paired differences and the divergences (NaN as null)."""
    paired = pd.DataFrame(columns=PAIRED_COLUMNS) if paired is None else paired
    reference = None if best is None else best.get("reference")
    return {
        "score_against": yardstick,
        "criterion": CRITERION,
        "best": best,
        "best_line": best_line(best),
        "std": "sample standard deviation over seeds (ddof = 1); null for one seed",
        "reference": reference,
        "paired_test": PAIRED_TEST,
        "rows": _rows_with_paired(table, paired, reference),
        "cells": [
            {
                "key": c.key,
                "aligner": c.aligner,
                "encoder": c.encoder,
                "variant": c.variant,
                "point": dict(c.point),
                "seed": c.seed,
                "status": status[c.key],
                "folder": str(Path(CELLS_DIR) / c.key),
            }
            for c in cells
        ],
        "paired": [{k: _json_safe(v) for k, v in r.items()} for r in paired.to_dict("records")],
        "divergence": [
            {k: _json_safe(v) for k, v in r.items()} for r in divergence.to_dict("records")
        ],
    }


def write_outputs(
    out: Path,
    cells: Sequence[Cell],
    status: Mapping[str, CellStatus],
    table: pd.DataFrame,
    best: dict[str, Any] | None,
    divergence: pd.DataFrame,
    paired: pd.DataFrame | None = None,
    sensitivity: pd.DataFrame | None = None,
    yardstick: str = "labels",
) -> list[Path]:
    """Write compare.{csv,md,json}, compare.{png,svg}, paired.csv and divergence.csv
    (replacing them); with swept keys, sensitivity.csv and sensitivity-<key>.{png,svg}.
    The markdown, plots and best combination rank against ``yardstick``; the CSVs hold
    every yardstick the cells scored."""
    paired = pd.DataFrame(columns=PAIRED_COLUMNS) if paired is None else paired
    n_seeds = len({c.seed for c in cells})
    payload = json_payload(cells, status, table, best, divergence, paired, yardstick)
    written = {
        "compare.csv": table.to_csv(index=False),
        "compare.md": markdown_report(
            table, best, divergence, n_seeds, paired, sensitivity, yardstick
        ),
        "compare.json": json.dumps(payload, indent=2) + "\n",
        "paired.csv": paired.to_csv(index=False),
        "divergence.csv": divergence.to_csv(index=False),
    }
    files = []
    for name, text in written.items():
        atomic_write_text(out / name, text, force=True)
        files.append(out / name)
    if not table.empty:
        for fmt, data in plot(table, yardstick).items():
            atomic_write_bytes(out / f"compare.{fmt}", data, force=True)
            files.append(out / f"compare.{fmt}")
    if sensitivity is not None and not sensitivity.empty:
        return files + _write_sensitivity(out, sensitivity)
    return files


def _write_sensitivity(out: Path, sensitivity: pd.DataFrame) -> list[Path]:
    atomic_write_text(out / "sensitivity.csv", sensitivity.to_csv(index=False), force=True)
    files = [out / "sensitivity.csv"]
    for key in dict.fromkeys(sensitivity["key"]):
        for fmt, data in sensitivity_plot(sensitivity, key).items():
            path = out / f"sensitivity-{_UNSAFE_NAME.sub('_', key)}.{fmt}"
            atomic_write_bytes(path, data, force=True)
            files.append(path)
    return files


def _ci_text(row: Mapping[str, Any]) -> str:
    if math.isnan(row["ci95_low"]):
        return f"{row['mean']:.4f}"
    return f"{row['mean']:.4f} [{row['ci95_low']:.4f}, {row['ci95_high']:.4f}]"


def sensitivity_lines(sensitivity: pd.DataFrame, metric: str = "rmse_vx") -> list[str]:
    """The markdown's sensitivity section body: per swept key, one row per model × aligner ×
    encoder × other keys' values, one column per value of the key (``metric``: mean
    [95 % t-interval] over seeds)."""
    lines = [
        f"{HEADERS[metric]} per value of each swept key: mean [{CONFIDENCE_PCT} t-interval] "
        "over seeds, ablations excluded (every RMSE: `sensitivity.csv`; plots: "
        "`sensitivity-<key>.png`).",
    ]
    rows = sensitivity[sensitivity["metric"] == metric]
    for key, part in rows.groupby("key", sort=False):
        values = list(dict.fromkeys(part["value"]))
        lines += [
            "",
            f"### {key}",
            "",
            "| model | aligner | encoder | other keys | " + " | ".join(values) + " |",
            "|---|---|---|---|" + "---:|" * len(values),
        ]
        for (model, a, e, others), g in part.groupby(
            ["model", "aligner", "encoder", "others"], sort=False
        ):
            by_value = {r["value"]: _ci_text(r) for r in g.to_dict("records")}
            cells = [by_value.get(v, "") for v in values]
            lines.append(f"| {model} | {a} | {e} | {others} | " + " | ".join(cells) + " |")
    return lines


def _numeric(values: Sequence[str]) -> list[float] | None:
    try:
        return [float(v) for v in values]
    except ValueError:
        return None


def sensitivity_plot(
    sensitivity: pd.DataFrame, key: str, metric: str = "rmse_vx"
) -> dict[str, bytes]:
    """One panel per model: ``metric`` against the values of ``key`` (a numeric axis when
    every value is a number, else one tick per value), a line per aligner × encoder × other
    keys' values, mean with 95 % t-interval bars over seeds; PNG and SVG bytes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = sensitivity[(sensitivity["key"] == key) & (sensitivity["metric"] == metric)]
    models = list(dict.fromkeys(rows["model"]))
    values = list(dict.fromkeys(rows["value"]))
    numbers = _numeric(values)
    fig = Figure(figsize=(3.2 * len(models), 3.4), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(models), squeeze=False)[0]
    for ax, model in zip(axes, models, strict=True):
        part = rows[rows["model"] == model]
        for (a, e, others), g in part.groupby(["aligner", "encoder", "others"], sort=False):
            pos = {v: (numbers[i] if numbers else i) for i, v in enumerate(values)}
            x = np.array([pos[v] for v in g["value"]], dtype=float)
            mean = g["mean"].to_numpy(dtype=float)
            half = np.nan_to_num(g["ci95_high"].to_numpy(dtype=float) - mean)
            label = f"{a}/{e}" + (f" {others}" if others else "")
            ax.errorbar(x, mean, yerr=half, marker="o", capsize=3, label=label)
        if numbers is None:
            ax.set_xticks(range(len(values)), values, rotation=30, ha="right", fontsize=8)
        ax.set_title(model, fontsize=9)
        ax.set_xlabel(key)
        ax.set_ylabel(f"{HEADERS[metric]} ({'rad/s' if metric.endswith('wz') else 'm/s'})")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{HEADERS[metric]} against {key}: mean ± {CONFIDENCE_PCT} t-interval over seeds")
    return _figure_bytes(fig, dpi=110)


def _g(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def selection_markdown(
    selection: pd.DataFrame, ranks: pd.DataFrame, yardstick: str = "labels"
) -> str:
    """``selection.md``: each label-free score's Spearman ρ against the true target RMSE vx
    (over cells, distinct models and combinations' seed means), the cell it picks next to the
    truly best, and every cell's scores."""
    from dadyn.compare.selection import RANKED_OVER, SELECTION_MODEL, truth_column
    from dadyn.selection import SCORES

    lines = [
        "# Label-free model selection",
        "",
        f"Scores of each cell's zero-shot model ({SELECTION_MODEL}) that read no target label, "
        "each an estimate of its target MSE of vx (lower is better): `source_val` (source "
        "validation error), `iwv_*` (importance-weighted validation, Sugiyama et al. 2007), "
        "`dev_*` (deep embedded validation, You et al. 2019), `rv_*` (reverse validation, "
        "Zhong et al. 2010); `*_inputs`: domain classifier / reverse ridge on each input "
        "window's per-feature mean and std, `*_latents`: domain classifier / reverse k-NN on "
        "the model's latents. "
        f"Truth: `{truth_column(yardstick)}`, the target test RMSE vx against the "
        f"{YARDSTICK_NAMES[yardstick]}. `ess_*`: the weights' effective sample "
        "size (of the source validation windows scored). See docs/compare.md.",
        "",
        "## Spearman ρ against the true error, and each score's pick",
        "",
        "| score | over | n | ρ | p | picks | its RMSE vx | truly best | its RMSE vx | regret |",
        "|---|---|---:|---:|---:|---|---:|---|---:|---:|",
    ]
    for r in ranks.to_dict("records"):
        rho = _g(r["spearman_rho"])
        if not math.isnan(r["spearman_rho"]) and r["spearman_rho"] >= 0.7:
            rho = f"**{rho}**"
        lines.append(
            f"| {r['score']} | {r['over']} | {r['n']} | {rho} | {_g(r['p_value'])} | "
            f"{_g(r['picked'])} | {_g(r['picked_error'])} | {_g(r['best'])} | "
            f"{_g(r['best_error'])} | {_g(r['regret'])} |"
        )
    lines += ["", "Over: " + "; ".join(f"{k}: {v}" for k, v in RANKED_OVER.items()) + ". "
              "**Bold**: ρ ≥ 0.7.", "", "## Scores per cell", ""]  # fmt: skip
    columns = [c for c in selection.columns if c not in ("aligner", "encoder", "variant", "seed")]
    lines += ["| " + " | ".join(columns) + " |", "|---|" + "---:|" * (len(columns) - 1)]
    for r in selection.to_dict("records"):
        lines.append("| " + " | ".join(_g(r[c]) for c in columns) + " |")
    if selection[list(SCORES)].isna().all(axis=None):
        lines += ["", "(no cell has the zero-shot model's selection inputs)"]
    return "\n".join(lines) + "\n"


def write_selection(
    out: Path, selection: pd.DataFrame, ranks: pd.DataFrame, yardstick: str = "labels"
) -> list[Path]:
    """Write ``selection.csv`` (every cell's scores and true error), ``selection_rho.csv``
    (the ranks) and ``selection.md`` (replacing them); nothing without a finished cell."""
    if selection.empty:
        return []
    written = {
        "selection.csv": selection.to_csv(index=False),
        "selection_rho.csv": ranks.to_csv(index=False),
        "selection.md": selection_markdown(selection, ranks, yardstick),
    }
    for name, text in written.items():
        atomic_write_text(out / name, text, force=True)
    return [out / name for name in written]
