"""``dadyn estimate FILE --input LOG [--mapping MAP.toml] --out PRED.csv|parquet``: an exported
model over a whole log, with its errors against the log's labels (at every sample, and at the
windows the run scored) and poses when it has them."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dadyn.cli.errors import CliError

if TYPE_CHECKING:
    import pandas as pd

    from dadyn.export.estimate import Estimate
    from dadyn.export.estimator import Estimator
    from dadyn.export.metadata import ExportMeta


def _metrics_line(what: str, metrics: dict[str, float]) -> str:
    units = {"vx": "m/s", "vy": "m/s", "wz": "rad/s"}
    parts = [
        f"{c} RMSE {metrics[f'rmse_{c}']:.4g} MAE {metrics[f'mae_{c}']:.4g} {u}"
        for c, u in units.items()
    ]
    return f"{what}: " + "; ".join(parts)


def _windows_what(result: Estimate, meta: ExportMeta) -> str:
    """How the run's windows were cut, and how many of them were scored."""
    scored, labelled = len(result.window_ends), result.labelled_windows
    count = f"{scored} windows" if scored == labelled else f"{scored} of {labelled} windows"
    return (
        f"at the run's windows ({meta.window_length} samples every {meta.window_stride}, "
        f"label at the last; {count})"
    )


def estimate(
    file: Annotated[Path, typer.Argument(help="A model written by `dadyn export`.")],
    input_log: Annotated[
        Path, typer.Option("--input", help="A canonical recording, or a log with --mapping.")
    ],
    out: Annotated[
        Path,
        typer.Option("--out", help="PRED.csv or PRED.parquet to write (time, vx, vy, wz)."),
    ],
    mapping: Annotated[
        Path | None,
        typer.Option(help="Import mapping (TOML): read the log as `dadyn import` does."),
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option(help="Trajectory plot (PNG); default: beside --out, *_trajectory.png."),
    ] = None,
    max_gap: Annotated[int, typer.Option(help="Samples a missing sensor value is held for.")] = 5,
    force: Annotated[bool, typer.Option(help="Replace --out and the plot.")] = False,
    robot: Annotated[
        str | None,
        typer.Option(
            help="The robot that recorded the log, checked against its descriptor (default: "
            "the model's; a log whose sidecar names another robot is refused without it)."
        ),
    ] = None,
    fuse: Annotated[
        bool,
        typer.Option(
            help="Also run the fused-odometry filter (docs/odometry.md) and write its track "
            "(x, y, depth, heading, variances) beside --out, as *_fused.csv|parquet."
        ),
    ] = False,
) -> None:
    """Estimate (vx, vy, wz) for every sample of a log; score and dead-reckon when it can."""
    from dadyn.export.estimate import estimate_log, plot_track, read_log, write_estimate
    from dadyn.export.estimator import Estimator

    if max_gap < 0:
        raise CliError(f"--max-gap must be at least 0 samples, got {max_gap}")
    est = Estimator.load(file, max_gap=max_gap)
    log = read_log(input_log, mapping)
    result = estimate_log(est, log, robot=robot)
    write_estimate(result, out, force=force)
    n = len(result.table())
    typer.echo(f"{n} of {len(result.time)} samples estimated by {est.meta.model!r}: {out}")
    if result.metrics is not None:
        typer.echo(_metrics_line("against the log's labels", result.metrics))
    if result.window_metrics is not None:
        typer.echo(_metrics_line(_windows_what(result, est.meta), result.window_metrics))
    if result.track is not None:
        track = result.track
        where = plot or out.with_name(out.stem + "_trajectory.png")
        plot_track(track, where, title=f"{est.meta.model} on {input_log.name}", force=force)
        typer.echo(
            f"dead reckoning: final position error {track.final_error_pct:.2f} %, mean "
            f"{track.mean_error_pct:.2f} % of {track.distance:.2f} m travelled; plot: {where}"
        )
    if fuse:
        _fuse(log.table, result, est, out, robot or est.meta.robot, str(input_log), force)


def _fuse(
    table: pd.DataFrame,
    result: Estimate,
    est: Estimator,
    out: Path,
    robot: str,
    log: str,
    force: bool,
) -> None:
    """``--fuse``: the estimates through the fused-odometry filter, beside ``out``."""
    from dadyn.export.dead_reckoning import fuse_estimates

    where = out.with_name(out.stem + "_fused" + out.suffix)
    cols = list(est.meta.output_columns)
    path, scored, _ = fuse_estimates(
        table, result.velocity, cols, robot, log=log, out=where, force=force
    )
    typer.echo(f"fused odometry (docs/odometry.md): {path}")
    if scored is not None:
        t = scored.track
        typer.echo(
            f"fused: final position error {t.final_error_pct:.2f} %, mean "
            f"{t.mean_error_pct:.2f} %; NEES in the 95 % band at "
            f"{100 * scored.nees_in_band:.0f} % of the posed samples"
        )
