"""The measurements of ``docs/similarity.md``: every scaler's table, and zero-shot error
against the similarity ratio.

Each figure is one or more ``dadyn compare`` runs (cached per cell, so a rerun only finishes
what is missing), then a table or plot made from their ``compare.json``::

    python experiments/similarity.py table --scalers zscore,pooled,source,similarity --seeds 3
    python experiments/similarity.py ratio --scales 1.0,0.7,0.5,0.3 --seeds 3

``table`` runs ucat → microcat once per scaler; ``ratio`` runs U-CAT against its own scaled
copies (``-o target.params.scale=s``, target simulator seed 1 so that s = 1 is new recordings
of the same robot). Both write markdown (and ``ratio`` a PNG) into ``--out``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True)

COMPONENTS = ("vx", "vy", "wz")
RATIO_MODELS = ("target-only", "source-only", "AE source head")


def compare(
    out: Path, *args: str, seeds: int, workers: int, replot: bool = False
) -> list[dict[str, Any]]:
    """Run ``dadyn compare`` (mmd, cnn) into ``out`` with ``args`` (unless ``replot``: read
    the comparison already there); its table's rows."""
    cmd = [
        sys.executable, "-m", "dadyn", "compare", "--aligners", "mmd", "--seeds", str(seeds),
        "--workers", str(workers), "--quiet", "--out", str(out), *args,
    ]  # fmt: skip
    if not replot:
        subprocess.run(cmd, check=True)
    elif not (out / "compare.json").is_file():
        typer.echo(f"{out}: no comparison to redraw; left out", err=True)
        return []
    return json.loads((out / "compare.json").read_text(encoding="utf-8"))["rows"]


def _cell(row: dict[str, Any], metric: str) -> str:
    mean, std = row[f"{metric}_mean"], row[f"{metric}_std"]
    return f"{mean:.4f}" if std is None else f"{mean:.4f} ± {std:.4f}"


def _write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


@app.command()
def table(
    scalers: Annotated[str, typer.Option(help="Comma-separated scaler plugins.")] = (
        "zscore,pooled,source,similarity"
    ),
    seeds: Annotated[int, typer.Option(help="Seeds per scaler.")] = 3,
    workers: Annotated[int, typer.Option(help="Cells at once.")] = 2,
    out: Annotated[Path, typer.Option(help="Folder of the runs and tables.")] = Path(
        "runs/similarity-table"
    ),
    override: Annotated[
        list[str] | None, typer.Option("-o", help="key=value for every run, e.g. a scaler param.")
    ] = None,
) -> None:
    """The five models × each scaler, ucat → microcat: RMSE vx / vy / wz, mean ± std."""
    lines = [
        "| scaler | model | RMSE vx [m/s] | RMSE vy [m/s] | RMSE wz [rad/s] |",
        "|---|---|---:|---:|---:|",
    ]
    extra = [a for o in override or [] for a in ("-o", o)]
    for name in scalers.split(","):
        rows = compare(
            out / name, "-o", f"scaler.name={name}", *extra, seeds=seeds, workers=workers
        )
        for r in rows:
            cells = " | ".join(_cell(r, f"rmse_{c}") for c in COMPONENTS)
            lines.append(f"| {name} | {r['model']} | {cells} |")
    _write(out / "table.md", "\n".join(lines) + "\n")
    typer.echo("\n".join(lines))


@app.command()
def features(
    source: Annotated[str, typer.Option(help="Source robot.")] = "ucat",
    target: Annotated[str, typer.Option(help="Target robot.")] = "microcat",
    scaler: Annotated[str, typer.Option(help="Scaler plugin.")] = "similarity",
    override: Annotated[
        list[str] | None, typer.Option("-o", help="scaler parameter key=value, e.g. rate=...")
    ] = None,
    target_param: Annotated[
        list[str] | None, typer.Option("-t", help="target robot parameter, e.g. scale=0.5")
    ] = None,
) -> None:
    """How the target's training features look through the scaler fitted for a run: each
    column's mean and std (the source's are 0 and 1 under a source-standardised scaler), and
    the reference scales. No label is read."""
    from dadyn.config_file import apply_overrides
    from dadyn.data.scaler import scaler_input
    from dadyn.folder_robot import resolve_robot
    from dadyn.registry import registry

    inputs = []
    for name, given in ((source, []), (target, target_param or [])):
        robot = resolve_robot(name, apply_overrides({}, given))
        train = [r for r in robot.recordings() if r.meta.split == "train"]
        inputs.append(scaler_input(robot.descriptor().name, train, robot.descriptor()))
    params = apply_overrides({}, override or [])
    fitted = registry("scalers").create(scaler, params).fit(inputs[0], inputs[1])
    for inp, s in zip(inputs, fitted, strict=True):
        refs = ", ".join(f"{k} = {v:.4g}" for k, v in s.stats.items())
        typer.echo(f"{inp.robot}: {refs or 'no reference scales'}")
    z = [s.features(inp.features) for inp, s in zip(inputs, fitted, strict=True)]
    src, tgt = inputs[0].robot, inputs[1].robot
    typer.echo(f"| feature | {src} mean | {src} std | {tgt} mean | {tgt} std |")
    typer.echo("|---|---:|---:|---:|---:|")
    for j, name in enumerate(inputs[0].feature_names):
        a, b = z[0][:, j], z[1][:, j]
        typer.echo(f"| {name} | {a.mean():.2f} | {a.std():.2f} | {b.mean():.2f} | {b.std():.2f} |")


@app.command()
def ratio(
    scales: Annotated[str, typer.Option(help="Comma-separated target scales s.")] = (
        "1.0,0.7,0.5,0.3"
    ),
    scalers: Annotated[str, typer.Option(help="Comma-separated scaler plugins.")] = (
        "zscore,similarity"
    ),
    seeds: Annotated[int, typer.Option(help="Seeds per point.")] = 3,
    workers: Annotated[int, typer.Option(help="Cells at once.")] = 2,
    out: Annotated[Path, typer.Option(help="Folder of the runs, table and plot.")] = Path(
        "runs/similarity-ratio"
    ),
    replot: Annotated[
        bool, typer.Option(help="Only redraw from the comparisons already in --out.")
    ] = False,
) -> None:
    """Zero-shot RMSE against the similarity ratio: U-CAT → U-CAT scaled by s."""
    points: list[dict[str, Any]] = []
    for name in scalers.split(","):
        for s in scales.split(","):
            rows = compare(
                out / f"{name}-s{s}",
                "--source", "ucat", "--target", "ucat",
                "-o", f"target.params.scale={s}", "-o", "target.params.seed=1",
                "-o", f"scaler.name={name}",
                seeds=seeds, workers=workers, replot=replot,
            )  # fmt: skip
            points += [
                {"scaler": name, "scale": float(s), **r} for r in rows if r["model"] in RATIO_MODELS
            ]
    _write(out / "ratio.json", json.dumps(points, indent=2) + "\n")
    lines = ["| scaler | s | model | RMSE vx [m/s] | RMSE vy [m/s] | RMSE wz [rad/s] |"]
    lines.append("|---|---:|---|---:|---:|---:|")
    for p in points:
        cells = " | ".join(_cell(p, f"rmse_{c}") for c in COMPONENTS)
        lines.append(f"| {p['scaler']} | {p['scale']:g} | {p['model']} | {cells} |")
    _write(out / "ratio.md", "\n".join(lines) + "\n")
    _plot(points, out / "ratio.png")
    typer.echo("\n".join(lines))


def _plot(points: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), layout="constrained")
    styles = {"zscore": "--", "similarity": "-"}
    for ax, comp in zip(axes, COMPONENTS, strict=True):
        for scaler in dict.fromkeys(p["scaler"] for p in points):
            for model in RATIO_MODELS:
                pts = sorted(
                    (p for p in points if p["scaler"] == scaler and p["model"] == model),
                    key=lambda p: p["scale"],
                )
                if not pts or (model == "target-only" and scaler != "zscore"):
                    continue
                label = (
                    "target-only (reference)" if model == "target-only" else f"{model}, {scaler}"
                )
                ax.errorbar(
                    [p["scale"] for p in pts],
                    [p[f"rmse_{comp}_mean"] for p in pts],
                    yerr=[p[f"rmse_{comp}_std"] or 0.0 for p in pts],
                    linestyle=":" if model == "target-only" else styles.get(scaler, "-."),
                    marker="o",
                    capsize=3,
                    label=label,
                )
        ax.set_xlabel("target scale s (× U-CAT)")
        ax.set_ylabel(f"RMSE {comp} [{'rad/s' if comp == 'wz' else 'm/s'}]")
        ax.invert_xaxis()
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Zero-shot error against the similarity ratio (U-CAT → U-CAT × s, mean ± std)")
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(path)


if __name__ == "__main__":
    app()
