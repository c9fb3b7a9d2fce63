"""A comparison's outputs: ``compare.md``, ``compare.png`` / ``compare.svg``, ``compare.json``,
``compare.csv``, ``paired.csv`` and ``divergence.csv``, from the analysed tables
(:mod:`dadyn.compare.analyse`)."""

from __future__ import annotations

import io
import json
import math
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
from dadyn.evaluate import COMPONENTS, METRIC_COLUMNS
from dadyn.report.tables import HEADERS

if TYPE_CHECKING:
    from dadyn.compare.execute import CellStatus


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
        "| aligner | encoder | measure | none | aligned | reduced in |",
        "|---|---|---|---:|---:|---:|",
    ]
    for (a, e, m), g in divergence.groupby(["aligner", "encoder", "measure"], sort=False):
        lines.append(
            f"| {a} | {e} | {m} | {_fmt(g['none'].mean(), g['none'].std())} | "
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


def _paired_lines(paired: pd.DataFrame, reference: str | None) -> list[str]:
    """The markdown's paired section body: one row per combination × model, one column per
    RMSE component."""
    if reference is None:
        return ["(needs a reference aligner: `none` in the grid, or `--reference NAME`)"]
    if paired.empty:
        return [f"(no combination shares its encoder and variant with {reference}'s cells)"]
    lines = [
        f"Paired difference from `{reference}` (aligner − {reference}; negative: lower error), "
        f"over seeds × target test recordings: mean [{CONFIDENCE_PCT} bootstrap CI], "
        f"Wilcoxon signed-rank p. **Bold**: significant (p < {ALPHA} and the CI excludes 0). "
        "MAE: `paired.csv`.",
        "",
        "| aligner | encoder | variant | model | pairs | "
        + " | ".join(HEADERS[m] for m in PAIRED_MD_METRICS)
        + " |",
        "|---|---|---|---|---:|" + "---:|" * len(PAIRED_MD_METRICS),
    ]
    short = []
    for (a, e, v, model), g in paired.groupby([*KEYS, "model"], sort=False):
        by_metric = {r["metric"]: r for r in g.to_dict("records")}
        n = int(g["n_pairs"].min())
        if n < 2:
            short.append(f"{a}/{e}/{v}/{model}")
        cells = [_paired_md(by_metric[m]) if m in by_metric else "" for m in PAIRED_MD_METRICS]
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
) -> str:
    """``compare.md``: the table as mean ± std, the best combination, the paired differences
    from the reference (``best["reference"]``), the divergences."""
    head = (
        "| aligner | encoder | variant | model | "
        + " | ".join(HEADERS[c] for c in METRIC_COLUMNS)
        + " |"
    )
    lines = [
        "# Aligner × encoder comparison",
        "",
        f"Mean ± sample std (ddof = 1) over {n_seeds} seed(s) of RMSE and MAE on the target's "
        "test recordings (m/s for vx, vy; rad/s for wz). Variants: full (as configured), "
        "no_dyn (λ_dyn = 0), no_align (λ_align = 0).",
        "",
        best_line(best) + ".",
        "",
        head,
        "|---|---|---|---|" + "---:|" * len(METRIC_COLUMNS),
    ]
    for _, r in table.iterrows():
        cells = [_fmt(r[f"{m}_mean"], r[f"{m}_std"]) for m in METRIC_COLUMNS]
        lines.append(
            f"| {r['aligner']} | {r['encoder']} | {r['variant']} | {r['model']} | "
            + " | ".join(cells)
            + " |"
        )
    reference = None if best is None else best.get("reference")
    lines += ["", "## Paired differences from the reference aligner", ""]
    lines += _paired_lines(
        pd.DataFrame(columns=PAIRED_COLUMNS) if paired is None else paired, reference
    )
    lines += ["", "## Divergence between the robots' test latents", ""]
    lines += _divergence_lines(divergence)
    return "\n".join(lines) + "\n"


def plot(table: pd.DataFrame) -> dict[str, bytes]:
    """The zero-shot row's RMSE of vx, vy and wz per combination, mean with std bars, as
    PNG and SVG bytes."""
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
        mean = rows[f"rmse_{comp}_mean"].to_numpy(dtype=float)
        std = np.nan_to_num(rows[f"rmse_{comp}_std"].to_numpy(dtype=float))
        ax.bar(x, mean, yerr=std, capsize=3, color=colour)
        ax.set_xticks(x, labels, rotation=45, ha="right", fontsize=8)
        unit = "rad/s" if comp == "wz" else "m/s"
        ax.set_title(f"RMSE {comp}")
        ax.set_ylabel(unit)
    fig.suptitle(f"{ZERO_SHOT} (zero-shot on the target), mean ± std over seeds")
    out: dict[str, bytes] = {}
    for fmt in ("png", "svg"):
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=120)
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
) -> dict[str, Any]:
    """``compare.json``: the criterion and best combination, the table's rows (with their
    paired differences from the reference), every cell with its status and folder, the
    paired differences and the divergences (NaN as null)."""
    paired = pd.DataFrame(columns=PAIRED_COLUMNS) if paired is None else paired
    reference = None if best is None else best.get("reference")
    return {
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
                "seed": c.seed,
                "status": status[c.key],
                "folder": str(Path("cells") / c.key),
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
) -> list[Path]:
    """Write compare.{csv,md,json}, compare.{png,svg}, paired.csv and divergence.csv
    (replacing them)."""
    paired = pd.DataFrame(columns=PAIRED_COLUMNS) if paired is None else paired
    n_seeds = len({c.seed for c in cells})
    payload = json_payload(cells, status, table, best, divergence, paired)
    written = {
        "compare.csv": table.to_csv(index=False),
        "compare.md": markdown_report(table, best, divergence, n_seeds, paired),
        "compare.json": json.dumps(payload, indent=2) + "\n",
        "paired.csv": paired.to_csv(index=False),
        "divergence.csv": divergence.to_csv(index=False),
    }
    files = []
    for name, text in written.items():
        atomic_write_text(out / name, text, force=True)
        files.append(out / name)
    if not table.empty:
        for fmt, data in plot(table).items():
            atomic_write_bytes(out / f"compare.{fmt}", data, force=True)
            files.append(out / f"compare.{fmt}")
    return files
