"""``dadyn run``: train the paper's five models on two robots and score them."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dadyn.cli.console import console

if TYPE_CHECKING:
    from dadyn.experiment import ExperimentConfig

ConfigOpt = Annotated[
    Path | None, typer.Option("--config", help="Experiment config (TOML, JSON or YAML).")
]
CacheOpt = Annotated[
    Path | None,
    typer.Option(
        help="Simulated-data cache of the simulated robots (default $DADYN_CACHE_DIR/sim, "
        "else ~/.cache/dadyn/sim); the same as -o source.params.cache_dir=... for each."
    ),
]
QuietOpt = Annotated[bool, typer.Option(help="No progress bars.")]
SourceOpt = Annotated[str | None, typer.Option(help="Source robot (default ucat).")]
TargetOpt = Annotated[str | None, typer.Option(help="Target robot (default microcat).")]
EpochsOpt = Annotated[int | None, typer.Option(help="Training epochs (default 50).")]


def _run_dir(cfg: ExperimentConfig, out: Path | None, force: bool) -> tuple[Path, str, str]:
    """The run folder and the two robots' display names; refuses a folder with results."""
    from dadyn.folder_robot import resolve_robot, robot_label
    from dadyn.report.run_folder import RESULT_FILES

    src = robot_label(cfg.source.name, resolve_robot(cfg.source.name, cfg.source.params))
    tgt = robot_label(cfg.target.name, resolve_robot(cfg.target.name, cfg.target.params))
    run_dir = out or Path("runs") / (
        f"{src}-to-{tgt}-{cfg.aligner.name}-{cfg.encoder.name}-seed{cfg.seed}"
    )
    if not force and any((run_dir / f).exists() for f in RESULT_FILES):
        raise FileExistsError(f"{run_dir} already holds results; pass --force to overwrite")
    return run_dir, src, tgt


def run(
    source: SourceOpt = None,
    target: TargetOpt = None,
    aligner: Annotated[str | None, typer.Option(help="Aligner plugin (default mmd).")] = None,
    encoder: Annotated[str | None, typer.Option(help="Encoder plugin (default cnn).")] = None,
    baseline_encoder: Annotated[
        str | None,
        typer.Option(help="Encoder plugin of the baselines (default: the paper's CNN)."),
    ] = None,
    probe: Annotated[str | None, typer.Option(help="Probe plugin (default linear).")] = None,
    epochs: EpochsOpt = None,
    seed: Annotated[int | None, typer.Option(help="Seed of the run (default 0).")] = None,
    target_minutes: Annotated[
        float | None,
        typer.Option(help="Labelled minutes of the target's training recordings (default all)."),
    ] = None,
    target_val_minutes: Annotated[
        float | None,
        typer.Option(help="Labelled minutes of its validation recordings (default all)."),
    ] = None,
    rows: Annotated[
        str | None, typer.Option(help="Rows of the table: paper (default), few-shot or all.")
    ] = None,
    out: Annotated[Path | None, typer.Option(help="Run folder (default runs/<names>).")] = None,
    config: ConfigOpt = None,
    override: Annotated[
        list[str] | None,
        typer.Option("-o", "--override", help="key=value, e.g. -o train.lambda_dyn=0"),
    ] = None,
    cache_dir: CacheOpt = None,
    force: Annotated[bool, typer.Option(help="Overwrite results in the run folder.")] = False,
    quiet: QuietOpt = False,
) -> None:
    """Train the paper's five models and score them on the target's test recordings."""
    import time

    from dadyn.cli.progress import RichReporter
    from dadyn.config_file import experiment_config
    from dadyn.experiment import run_experiment
    from dadyn.report.run_folder import write_run
    from dadyn.report.tables import rich_table

    flags = {
        "source.name": source,
        "target.name": target,
        "aligner.name": aligner,
        "encoder.name": encoder,
        "baseline_encoder.name": baseline_encoder,
        "probe.name": probe,
        "train.epochs": epochs,
        "seed": seed,
        "target_labels.minutes": target_minutes,
        "target_labels.val_minutes": target_val_minutes,
        "rows": rows,
    }
    cfg = experiment_config(config, flags, override or [], cache_dir=cache_dir)
    run_dir, src_label, tgt_label = _run_dir(cfg, out, force)
    started = time.perf_counter()
    with RichReporter(console, quiet=quiet) as reporter:
        results = run_experiment(cfg, reporter=reporter)
    wall = time.perf_counter() - started
    write_run(results, run_dir, force=force, wall_time=wall)
    console.print(
        rich_table(
            results.table,
            title=f"{src_label} → {tgt_label} ({cfg.aligner.name}), target test recordings",
        )
    )
    console.print(f"results in {run_dir}/ ({wall:.0f} s)", soft_wrap=True)
