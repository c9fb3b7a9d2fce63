"""``dadyn compare``: a thin command over :mod:`dadyn.compare`."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from dadyn.registry import PluginError

console = Console()

DEFAULT_ALIGNERS = "mmd,kl,dann,coral,none"


class _UsageError(ValueError):
    """A flag or override the command cannot use."""


def _names(text: str, flag: str) -> tuple[str, ...]:
    names = [n.strip() for n in text.split(",")]
    if not any(names):
        raise _UsageError(f"{flag} names nothing")
    if not all(names):
        raise _UsageError(f"{flag} has an empty name in {text!r}")
    for name in names:
        if names.count(name) > 1:
            raise _UsageError(f"{flag} names {name!r} twice")
    return tuple(names)


def _seeds(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1 or str(value) != text.strip():
        raise _UsageError(f"--seeds must be a positive whole number of seeds, got {text!r}")
    return value


def _split_overrides(
    overrides: list[str],
) -> tuple[list[str], dict[str, list[str]], dict[str, list[str]]]:
    """Base-config overrides, and ``aligners.<name>.<param>`` / ``encoders.<name>.<param>``
    overrides per plugin name (as ``<param>=<value>``)."""
    base: list[str] = []
    per: dict[str, dict[str, list[str]]] = {"aligners": {}, "encoders": {}}
    for item in overrides:
        key, sep, value = item.partition("=")
        parts = key.strip().split(".")
        if sep and parts[0] in per:
            if len(parts) < 3 or not all(parts):
                raise _UsageError(
                    f"-o {item}: give plugin parameters as {parts[0]}.<name>.<parameter>=<value>"
                )
            per[parts[0]].setdefault(parts[1], []).append(".".join(parts[2:]) + "=" + value)
        elif sep and parts[0] in ("aligner", "encoder", "seed"):
            flag = {"aligner": "--aligners", "encoder": "--encoders", "seed": "--seeds"}[parts[0]]
            raise _UsageError(
                f"-o {item}: compare sets {parts[0]} per cell; use {flag}"
                + (
                    f", and -o {parts[0]}s.<name>.<parameter>=<value> for parameters"
                    if parts[0] != "seed"
                    else ""
                )
            )
        else:
            base.append(item)
    return base, per["aligners"], per["encoders"]


def _params(overrides: dict[str, list[str]]) -> dict[str, dict[str, Any]]:
    from dadyn.config_file import apply_overrides

    return {name: apply_overrides({}, items) for name, items in overrides.items()}


def _cell(mean: float, std: float) -> str:
    return f"{mean:.4f}" if math.isnan(std) else f"{mean:.4f} ± {std:.4f}"


def compare(
    source: Annotated[str | None, typer.Option(help="Source robot (default ucat).")] = None,
    target: Annotated[str | None, typer.Option(help="Target robot (default microcat).")] = None,
    aligners: Annotated[
        str, typer.Option(help="Comma-separated aligner plugins.")
    ] = DEFAULT_ALIGNERS,
    encoders: Annotated[str, typer.Option(help="Comma-separated encoder plugins.")] = "cnn",
    seeds: Annotated[str, typer.Option(help="Seeds per combination (0, 1, …).")] = "3",
    epochs: Annotated[int | None, typer.Option(help="Training epochs (default 50).")] = None,
    ablations: Annotated[
        str | None,
        typer.Option(
            help="Comma-separated: dyn (λ_dyn = 0), align (λ_align = 0); for the first "
            "aligner and encoder."
        ),
    ] = None,
    out: Annotated[
        Path | None, typer.Option(help="Comparison folder (default runs/compare-<robots>).")
    ] = None,
    config: Annotated[
        Path | None, typer.Option("--config", help="Base experiment config (TOML, JSON, YAML).")
    ] = None,
    override: Annotated[
        list[str] | None,
        typer.Option(
            "-o",
            "--override",
            help="key=value on the base config (-o train.batch_size=128), or a plugin's "
            "parameter (-o aligners.mmd.sigma=0.5, -o encoders.gru.hidden=64).",
        ),
    ] = None,
    workers: Annotated[
        int | None, typer.Option(help="Cells run at once (default: one per CPU core).")
    ] = None,
    cache_dir: Annotated[
        Path | None, typer.Option(help="Simulated-data cache (default ~/.cache/dadyn).")
    ] = None,
    quiet: Annotated[bool, typer.Option(help="No progress bars.")] = False,
) -> None:
    """Compare aligners × encoders over seeds: a table, a plot and each aligner's divergence.

    Finished cells (same resolved config) are skipped on a rerun; changed ones are rerun.
    """
    from dadyn.cli_progress import RichReporter
    from dadyn.compare import CompareError, CompareGrid, best_line, plan, run_compare
    from dadyn.config_file import ConfigFileError, apply_overrides, deep_merge, read_config_file
    from dadyn.experiment import ExperimentConfig

    def fail(message: str) -> typer.Exit:
        typer.echo(f"error: {message}", err=True)
        return typer.Exit(1)

    try:
        aligner_names = _names(aligners, "--aligners")
        encoder_names = _names(encoders, "--encoders")
        n_seeds = _seeds(seeds)
        ablation_names = _names(ablations, "--ablations") if ablations else ()
        if workers is not None and workers < 1:
            raise _UsageError(f"--workers must be at least 1, got {workers}")
        base_items, aligner_items, encoder_items = _split_overrides(list(override or []))
        data = deep_merge(
            ExperimentConfig().model_dump(mode="json"), read_config_file(config) if config else {}
        )
        flags = {"source.name": source, "target.name": target, "train.epochs": epochs}
        data = apply_overrides(data, [f"{k}={v}" for k, v in flags.items() if v is not None])
        data = apply_overrides(data, base_items)
        grid = CompareGrid(
            base=data,
            aligners=aligner_names,
            encoders=encoder_names,
            seeds=n_seeds,
            ablations=ablation_names,
            aligner_params=_params(aligner_items),
            encoder_params=_params(encoder_items),
        )
        cells = plan(grid)
    except (_UsageError, ConfigFileError, CompareError, PluginError) as exc:
        raise fail(str(exc)) from None
    first = cells[0].config
    folder = out or Path("runs") / f"compare-{first.source.name}-to-{first.target.name}"
    try:
        with RichReporter(console, quiet=quiet) as reporter:
            result = run_compare(
                cells, folder, workers=workers, cache_dir=cache_dir, reporter=reporter
            )
    except CompareError as exc:
        raise fail(str(exc)) from None

    rows = result.table[result.table["model"] == "AE source head"]
    table = Table(title="AE source head (zero-shot on the target): RMSE, mean ± std over seeds")
    for col in ("aligner", "encoder", "variant", "RMSE vx", "RMSE vy", "RMSE wz"):
        table.add_column(col, justify="right" if col.startswith("RMSE") else "left")
    for _, r in rows.iterrows():
        table.add_row(
            r["aligner"],
            r["encoder"],
            r["variant"],
            *(_cell(r[f"rmse_{c}_mean"], r[f"rmse_{c}_std"]) for c in ("vx", "vy", "wz")),
        )
    console.print(table)
    if not result.divergence.empty:
        div = Table(title="each aligner's divergence on the test latents: none → aligned")
        for col in ("aligner", "encoder", "measure", "none", "aligned", "reduced"):
            div.add_column(col)
        for (a, e, m), g in result.divergence.groupby(
            ["aligner", "encoder", "measure"], sort=False
        ):
            div.add_row(
                a,
                e,
                m,
                f"{g['none'].mean():.4g}",
                f"{g['aligned'].mean():.4g}",
                f"{int(g['reduced'].sum())} of {len(g)} seeds",
            )
        console.print(div)
    console.print(best_line(result.best), soft_wrap=True)
    console.print(
        f"cells: {result.count('ran')} run, {result.count('rerun')} rerun (config changed or "
        f"incomplete), {result.count('skipped')} skipped (finished), "
        f"{result.count('failed')} failed",
        soft_wrap=True,
    )
    console.print(f"results in {folder}/", soft_wrap=True)
    for key, message in result.errors.items():
        typer.echo(f"error: cell {key} failed: {message}", err=True)
    if result.errors:
        raise typer.Exit(1)
