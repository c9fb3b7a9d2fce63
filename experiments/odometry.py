"""The measurements of ``docs/odometry.md``: a run folder's tracks, integrated and fused, with
and without position fixes, the NEES below / inside / above the band, and what limits them
(the heading's and the velocity's error)::

    python experiments/odometry.py RUN_DIR [--fix-every 0,60,30]

Reads only the run folder (``tracks.npz``, ``predictions.npz``) and the target's descriptor;
prints markdown tables.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
import typer

from dadyn.odometry import NEES_BAND, position_nees
from dadyn.report.saved import load_run
from dadyn.report.tracks import (
    GYRO_ONLY,
    TRUE_VELOCITY,
    label_free_rows,
    odometry_config,
    recording_tracks,
)

app = typer.Typer(add_completion=False)


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * a))


def _diagnose(run, rid: str, fused) -> tuple[float, float]:
    """The fused heading's final error [deg] against the camera's, and the fused (u + βu)
    forward-speed's mean error against the truth [m/s]."""
    table = run.tracks[rid].iloc[fused.fused.start :]
    yaw = table["pose_yaw"].to_numpy(float)
    seen = np.flatnonzero(np.isfinite(yaw))
    last = seen[-25:]
    heading = np.degrees(_wrap(fused.fused.state[last, 2] - yaw[last])).mean()
    if "true_vx" not in table.columns:
        return float(heading), float("nan")
    speed = fused.fused.state[:, 5] + fused.fused.state[:, 7]
    return float(heading), float(np.mean(speed - table["true_vx"].to_numpy(float)))


@app.command()
def main(
    run_dir: str,
    fix_every: Annotated[str, typer.Option(help="Fix periods [s], 0: none.")] = "0",
) -> None:
    """Print the tables."""
    run = load_run(run_dir)
    free = label_free_rows(run)
    base = odometry_config(run)
    print(f"filter: {base.model_dump()}\nNEES band {NEES_BAND}\n")
    for every in (float(x) for x in fix_every.split(",")):
        config = base.model_copy(update={"fix_every": every or None})
        print(f"## fixes: {'none' if not every else f'every {every:g} s'}\n")
        print(
            "| row | recording | integrated final / mean % | fused final / mean % | "
            "NEES below / in / above % | heading end ° | fused vx bias m/s |"
        )
        print("|---|---|---:|---:|---:|---:|---:|")
        recs = [recording_tracks(run, rid, config, free) for rid in run.recordings]
        for rec in (r for r in recs if r is not None):
            for m, res in rec.fused.items():
                integ = rec.tracks.get(m)
                cam = run.tracks[rec.recording][["pose_x", "pose_y"]].to_numpy(float)
                nees = position_nees(res.fused, cam[res.fused.start :], config.fix_std)
                v = nees[np.isfinite(nees)]
                lo, hi = (100 * np.mean(v < NEES_BAND[0]), 100 * np.mean(v > NEES_BAND[1]))
                heading, bias = _diagnose(run, rec.recording, res)
                i_cell = (
                    "—"
                    if integ is None
                    else (f"{integ.final_error_pct:.1f} / {integ.mean_error_pct:.1f}")
                )
                print(
                    f"| {m} | {rec.recording} | {i_cell} | {res.track.final_error_pct:.1f} / "
                    f"{res.track.mean_error_pct:.1f} | {lo:.0f} / {100 - lo - hi:.0f} / "
                    f"{hi:.0f} | {heading:+.1f} | "
                    + ("—" if m == GYRO_ONLY else f"{bias:+.4f}")
                    + " |"
                )
        means = {}
        for rec in (r for r in recs if r is not None):
            for m, res in rec.fused.items():
                means.setdefault(m, []).append(
                    (
                        res.track.final_error_pct,
                        res.track.mean_error_pct,
                        *(
                            (rec.tracks[m].final_error_pct, rec.tracks[m].mean_error_pct)
                            if m in rec.tracks
                            else (np.nan, np.nan)
                        ),
                    )
                )
        print("\n| row | integrated final / mean % (mean) | fused final / mean % (mean) |")
        print("|---|---:|---:|")
        for m, vals in means.items():
            a = (
                np.nanmean(np.array(vals, dtype=float), axis=0)
                if m != GYRO_ONLY
                else np.array(
                    [np.mean([v[0] for v in vals]), np.mean([v[1] for v in vals]), np.nan, np.nan]
                )
            )
            integ = "—" if m in (GYRO_ONLY,) else f"{a[2]:.1f} / {a[3]:.1f}"
            print(f"| {m} | {integ} | {a[0]:.1f} / {a[1]:.1f} |")
        print()
    _ = TRUE_VELOCITY


if __name__ == "__main__":
    app()
