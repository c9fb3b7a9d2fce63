"""A comparison's outputs: ``compare.md``, ``compare.png`` / ``compare.svg``, ``compare.json``,
``compare.csv`` and ``divergence.csv``, from the analysed table (:mod:`dadyn.compare.analyse`)."""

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
from dadyn.compare.analyse import CRITERION, ZERO_SHOT, best_line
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


def markdown_report(
    table: pd.DataFrame, best: dict[str, Any] | None, divergence: pd.DataFrame, n_seeds: int
) -> str:
    """``compare.md``: the table as mean ± std, the best combination, the divergences."""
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


def json_payload(
    cells: Sequence[Cell],
    status: Mapping[str, CellStatus],
    table: pd.DataFrame,
    best: dict[str, Any] | None,
    divergence: pd.DataFrame,
) -> dict[str, Any]:
    """``compare.json``: the criterion and best combination, the table's rows, every cell
    with its status and folder, the divergences (NaN as null)."""
    return {
        "criterion": CRITERION,
        "best": best,
        "best_line": best_line(best),
        "std": "sample standard deviation over seeds (ddof = 1); null for one seed",
        "rows": [{k: _json_safe(v) for k, v in r.items()} for r in table.to_dict("records")],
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
) -> list[Path]:
    """Write compare.{csv,md,json}, compare.{png,svg} and divergence.csv (replacing them)."""
    n_seeds = len({c.seed for c in cells})
    payload = json_payload(cells, status, table, best, divergence)
    written = {
        "compare.csv": table.to_csv(index=False),
        "compare.md": markdown_report(table, best, divergence, n_seeds),
        "compare.json": json.dumps(payload, indent=2) + "\n",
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
