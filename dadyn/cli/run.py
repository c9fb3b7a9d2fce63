"""``dadyn run``: train the paper's five models on two robots and score them."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dadyn.atomic import output_lock
from dadyn.cli.console import command_seconds, console
from dadyn.cli.errors import CliError, Interrupted
from dadyn.cli.options import (
    CacheOpt,
    ConfigOpt,
    OverrideOpt,
    PresetOpt,
    PrintConfigOpt,
    QuietOpt,
    ScoreAgainstOpt,
    config_flags,
)

if TYPE_CHECKING:
    from dadyn.cli.progress import RichReporter
    from dadyn.experiment import ExperimentConfig, Results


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
    from dadyn.run_folder import RunFolder

    srcs = [robot_label(c.name, resolve_robot(c.name, c.params)) for c in cfg.sources]
    tgt = robot_label(cfg.target.name, resolve_robot(cfg.target.name, cfg.target.params))
    src = "+".join(srcs)
    run_dir = out or Path("runs") / safe_name(
        "run folder name", default_run_name(cfg, srcs, tgt), "--source/--target", None
    )
    if resume and force:
        raise CliError(
            "--resume continues an unfinished run and --force starts one over; give one of them"
        )
    if resume and RunFolder(run_dir).is_complete():
        raise CliError(
            f"{run_dir} holds a complete run: nothing to resume; pass --force without --resume "
            "to overwrite it"
        )
    if not force and RunFolder(run_dir).is_complete():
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
    from dadyn.run_folder import RunFolder

    kept = has_checkpoints(run_dir / CHECKPOINT_DIR)
    resume = "; the same command with --resume continues from them"
    if writing:
        return Interrupted(
            f"interrupted while writing {run_dir}; the folder is unfinished (no "
            f"{RunFolder.COMPLETE}), and the same command rewrites it without --force"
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


@config_flags()
def run(
    flags: dict[str, object],
    score_against: ScoreAgainstOpt = "labels",
    out: Annotated[Path | None, typer.Option(help="Run folder (default runs/<names>).")] = None,
    config: ConfigOpt = None,
    preset: PresetOpt = None,
    override: OverrideOpt = None,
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
