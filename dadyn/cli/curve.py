"""``dadyn curve``: the label-efficiency curve (:mod:`dadyn.experiment.curve`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from dadyn.cli.compare import default_folder, run_options
from dadyn.cli.console import command_seconds, console
from dadyn.cli.errors import CliError
from dadyn.cli.options import (
    CacheOpt,
    ConfigOpt,
    ExecutorOpt,
    OverrideOpt,
    PresetOpt,
    PrintConfigOpt,
    QuietOpt,
    RayAddressOpt,
    ScoreAgainstOpt,
    config_flags,
)


def _minutes(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise CliError(f"--minutes must be comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise CliError(f"--minutes must be finite numbers, got {text!r}")
    if any(v < 0 for v in values) or len(set(values)) < len(values):
        raise CliError(f"--minutes must be distinct numbers ≥ 0, got {text!r}")
    return values


@config_flags(exclude=("seed", "target_minutes"), defaults={"rows": "all"})
def curve(
    flags: dict[str, object],
    minutes: Annotated[
        str, typer.Option(help="Comma-separated labelled target minutes.")
    ] = "0,0.5,1,2,5,10,20",
    seeds: Annotated[int, typer.Option(help="Seeds per budget (0, 1, …).")] = 3,
    out: Annotated[
        Path | None, typer.Option(help="Curve folder (default runs/curve-<robots>).")
    ] = None,
    config: ConfigOpt = None,
    preset: PresetOpt = None,
    override: OverrideOpt = None,
    workers: Annotated[int, typer.Option(help="Cells run at once, one torch thread each.")] = 1,
    executor: ExecutorOpt = "local",
    ray_address: RayAddressOpt = None,
    score_against: ScoreAgainstOpt = "labels",
    cache_dir: CacheOpt = None,
    print_config_only: PrintConfigOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Each row's RMSE against the target's labelled minutes: curve.csv, curve.md, curve.png.

    Each budget × seed is one ``dadyn run --target-minutes M --seed k``; finished cells (same
    config) are skipped on a rerun.
    """
    from dadyn.cli.progress import RichReporter
    from dadyn.cli.run import print_config
    from dadyn.config_file import experiment_config
    from dadyn.evaluate import check_yardstick
    from dadyn.experiment.curve import plan_curve, run_curve, write_curve

    check_yardstick(score_against)
    if seeds < 1:
        raise CliError(f"--seeds must be at least 1, got {seeds}")
    options = run_options(executor, ray_address, workers)
    base = experiment_config(config, flags, override or [], cache_dir=cache_dir, preset=preset)
    if print_config_only:
        print_config(base)
        return
    cells = plan_curve(base, _minutes(minutes), seeds)
    folder = out or default_folder("curve", [c.name for c in base.sources], base.target.name)
    with RichReporter(console, quiet=quiet) as reporter:
        table, ran = run_curve(cells, folder, reporter=reporter, **options)
    files, _ = write_curve(table, folder, seeds, score_against)
    console.print((folder / "curve.md").read_text(), soft_wrap=True)
    console.print(
        f"cells: {ran} run, {len(cells) - ran} skipped (finished); "
        f"results in {folder}/ ({', '.join(f.name for f in files)}; "
        f"{command_seconds():.0f} s)",
        soft_wrap=True,
    )
