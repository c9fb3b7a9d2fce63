"""``dadyn run``: train the paper's five models on two robots and score them."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dadyn.atomic import output_lock
from dadyn.cli.console import command_seconds, console
from dadyn.cli.errors import CliError, Interrupted

if TYPE_CHECKING:
    from dadyn.cli.progress import RichReporter
    from dadyn.experiment import ExperimentConfig, Results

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
ScalerOpt = Annotated[
    str | None, typer.Option(help="Scaler plugin (default zscore; similarity: dimensionless).")
]
EpochsOpt = Annotated[int | None, typer.Option(help="Training epochs (default 50).")]
ScoreAgainstOpt = Annotated[
    str,
    typer.Option(
        help="What the printed table, paired statistics, sensitivity, selection ρ and curve "
        "rank by: labels (the paper's), clean (labels of a perfect camera: clean_* columns) "
        "or truth (true_* columns). Every yardstick the test recordings have is saved."
    ),
]
PresetOpt = Annotated[
    str | None,
    typer.Option(
        help="A named, complete configuration to start from (a dadyn.presets plugin: paper, "
        "the default; recommended, the best measured); --config, the flags and -o apply on "
        "top. dadyn plugins show NAME says what one sets."
    ),
]
PrintConfigOpt = Annotated[
    bool,
    typer.Option(
        "--print-config",
        help="Print the resolved experiment config (YAML, which --config reads) and exit.",
    ),
]


def print_config(config: ExperimentConfig) -> None:
    """The resolved config as YAML on stdout, for ``--print-config``."""
    import yaml

    typer.echo(yaml.safe_dump(config.model_dump(mode="json"), sort_keys=False), nl=False)


ResumeOpt = Annotated[
    bool,
    typer.Option(
        help="Continue an interrupted run in its folder from its per-epoch checkpoints (the "
        "same config; the same final numbers as an uninterrupted run)."
    ),
]


def _run_dir(
    cfg: ExperimentConfig, out: Path | None, force: bool, resume: bool
) -> tuple[Path, str, str]:
    """The run folder and the two robots' display names; refuses a folder with a complete
    run (an interrupted run's folder, without the completion marker, is rewritten, or
    continued with ``resume``)."""
    from dadyn.experiment.run_name import default_run_name
    from dadyn.folder_robot import resolve_robot, robot_label
    from dadyn.names import safe_name
    from dadyn.report.run_folder import is_complete

    src = robot_label(cfg.source.name, resolve_robot(cfg.source.name, cfg.source.params))
    tgt = robot_label(cfg.target.name, resolve_robot(cfg.target.name, cfg.target.params))
    run_dir = out or Path("runs") / safe_name(
        "run folder name", default_run_name(cfg, src, tgt), "--source/--target", None
    )
    if resume and force:
        raise CliError(
            "--resume continues an unfinished run and --force starts one over; give one of them"
        )
    if resume and is_complete(run_dir):
        raise CliError(
            f"{run_dir} holds a complete run: nothing to resume; pass --force without --resume "
            "to overwrite it"
        )
    if not force and is_complete(run_dir):
        raise FileExistsError(
            f"{run_dir} already holds the results of this configuration; --out NEW_FOLDER "
            "keeps them and writes elsewhere, --force retrains and overwrites them"
        )
    return run_dir, src, tgt


def _start_over(folder: Path) -> None:
    """Remove an interrupted run's checkpoints (with a warning): a run without --resume
    trains from the start."""
    from dadyn.checkpoint import remove_checkpoints

    if folder.exists():
        typer.echo(
            f"warning: {folder}: the interrupted run's checkpoints are removed and training "
            "starts over (--resume continues from them)",
            err=True,
        )
        remove_checkpoints(folder)


def _train(
    cfg: ExperimentConfig,
    run_dir: Path,
    reporter: RichReporter,
    resume: bool,
    score_against: str = "labels",
) -> Results:
    """Run the experiment with per-epoch checkpoints in the run folder: those of the same
    config continued with ``resume`` (another config is refused before the data are loaded),
    else any there removed first. A yardstick the target's test recordings lack is refused
    before anything trains."""
    from dadyn.checkpoint import CHECKPOINT_DIR, check_resumable
    from dadyn.evaluate import require_yardstick
    from dadyn.experiment import load_dataset, run_experiment

    checkpoints = run_dir / CHECKPOINT_DIR
    if resume:
        check_resumable(checkpoints, cfg.model_dump(mode="json"))
    data = load_dataset(cfg)
    test = data.target.splits["test"]
    require_yardstick(
        ["labels", *test.references], score_against, what=f"{data.target.robot}'s test recordings"
    )
    if not resume:
        _start_over(checkpoints)
    return run_experiment(cfg, data=data, reporter=reporter, checkpoint_dir=checkpoints)


def _interrupted(reporter: RichReporter, run_dir: Path, writing: bool) -> Interrupted:
    """What Ctrl-C left: the checkpoints of the epochs done during training (nothing before
    the first); an unfinished folder during writing."""
    from dadyn.checkpoint import CHECKPOINT_DIR, has_checkpoints
    from dadyn.report.run_folder import COMPLETE_FILE

    kept = has_checkpoints(run_dir / CHECKPOINT_DIR)
    resume = "; the same command with --resume continues from them"
    if writing:
        return Interrupted(
            f"interrupted while writing {run_dir}; the folder is unfinished (no "
            f"{COMPLETE_FILE}), and the same command rewrites it without --force"
            + (
                f" (with --resume, from the checkpoints in {run_dir / CHECKPOINT_DIR})"
                if kept
                else ""
            )
        )
    where = reporter.where() or "while loading the data"
    if kept:
        return Interrupted(
            f"interrupted {where}; checkpoints of the finished epochs kept in "
            f"{run_dir / CHECKPOINT_DIR}{resume}"
        )
    return Interrupted(f"interrupted {where}; nothing written")


def _print_results(results: Results, run_dir: Path, title: str, score_against: str) -> None:
    """The table against ``score_against`` (refused, in one line, when the run's test
    recordings lack it), and which other yardsticks ``results.csv`` holds."""
    from dadyn.evaluate import require_yardstick, yardsticks_of
    from dadyn.report.tables import rich_table

    scored = yardsticks_of(results.table)
    yardstick = require_yardstick(scored, score_against, what=f"the results in {run_dir}")
    console.print(
        rich_table(results.table, title=f"{title}, target test recordings", yardstick=yardstick)
    )
    counts, total = results.scored, results.scored.get("labels", 0)
    if counts.get(yardstick, total) < total:
        console.print(
            f"scored against the {yardstick} on {counts[yardstick]} of {total} test recordings "
            "(the others lack its columns)",
            soft_wrap=True,
        )
    others = [y for y in scored if y != yardstick]
    if others:
        console.print(
            f"also scored against: {', '.join(others)} (every yardstick in {run_dir}/results.csv;"
            " --score-against picks the printed one)",
            soft_wrap=True,
        )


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
    scaler: ScalerOpt = None,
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
        str | None,
        typer.Option(
            help="Rows of the table: a row set (paper, the default; few-shot; baselines; all) "
            "or several joined by commas (paper,baselines)."
        ),
    ] = None,
    score_against: ScoreAgainstOpt = "labels",
    out: Annotated[Path | None, typer.Option(help="Run folder (default runs/<names>).")] = None,
    config: ConfigOpt = None,
    preset: PresetOpt = None,
    override: Annotated[
        list[str] | None,
        typer.Option("-o", "--override", help="key=value, e.g. -o train.lambda_dyn=0"),
    ] = None,
    cache_dir: CacheOpt = None,
    force: Annotated[bool, typer.Option(help="Overwrite results in the run folder.")] = False,
    resume: ResumeOpt = False,
    print_config_only: PrintConfigOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Train the paper's five models and score them on the target's test recordings."""
    from dadyn.config_file import experiment_config
    from dadyn.evaluate import check_yardstick

    check_yardstick(score_against)
    flags = {
        "source.name": source,
        "target.name": target,
        "aligner.name": aligner,
        "encoder.name": encoder,
        "baseline_encoder.name": baseline_encoder,
        "probe.name": probe,
        "scaler.name": scaler,
        "train.epochs": epochs,
        "seed": seed,
        "target_labels.minutes": target_minutes,
        "target_labels.val_minutes": target_val_minutes,
        "rows": rows,
    }
    cfg = experiment_config(config, flags, override or [], cache_dir=cache_dir, preset=preset)
    if print_config_only:
        print_config(cfg)
        return
    _run_and_print(cfg, out, force=force, resume=resume, quiet=quiet, score_against=score_against)


def _run_and_print(
    cfg: ExperimentConfig,
    out: Path | None,
    *,
    force: bool,
    resume: bool,
    quiet: bool,
    score_against: str,
) -> None:
    """Train and score ``cfg`` into its run folder, then print the table and the folder."""
    import time

    from dadyn.cli.progress import RichReporter
    from dadyn.report.run_folder import write_run

    run_dir, src_label, tgt_label = _run_dir(cfg, out, force, resume)
    started = time.perf_counter()
    reporter = RichReporter(console, quiet=quiet)
    writing = False
    try:
        with output_lock(run_dir), reporter:
            results = _train(cfg, run_dir, reporter, resume, score_against)
            wall = time.perf_counter() - started
            writing = True
            write_run(results, run_dir, force=force, wall_time=wall)
    except KeyboardInterrupt:
        raise _interrupted(reporter, run_dir, writing) from None
    _print_results(
        results,
        run_dir,
        f"{src_label} → {tgt_label} ({cfg.aligner.name}, {cfg.scaler.name} scaling)",
        score_against,
    )
    console.print(f"results in {run_dir}/ ({command_seconds():.0f} s)", soft_wrap=True)
