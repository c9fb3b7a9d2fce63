"""The tables of docs/simulator.md ("A twin from a descriptor"): each built-in robot's
hydrodynamic figures derived from its descriptor alone (:mod:`dadyn.sim.derive`) against its
hand-set ones, and the simulated speeds of both::

    python experiments/twin_figures.py ucat microcat --draws 8

For each figure: the hand-set value, the derived low, nominal and high, their ratio (the larger
over the smaller) and whether it is within 2×. Speeds: the cycle-mean surge speed of a 60 s
top-gait run (largest amplitude and frequency) and the 99th percentile of the horizontal speed
over a 5-minute mixed program, hand-set against derived (nominal), and the top speed's range
over ``--draws`` randomised draws. ``--timing`` adds the wall time of 20 minutes of one
recording (sensors and labels included, best of 3 on one core), hand-set against a randomised
twin draw, measured back to back.
"""

from __future__ import annotations

import time
from typing import Annotated

import numpy as np
import typer

from dadyn.robot import RobotDescriptor
from dadyn.sim.calibrate import steady_speed
from dadyn.sim.params import HydroParams
from dadyn.sim.robot import simulated_robot
from dadyn.sim.scenarios import make_program
from dadyn.sim.simulate import simulate_motion, simulate_recording
from dadyn.sim.twin import twin_spec

app = typer.Typer(add_completion=False)
TARGET_FACTOR = 2.0
TARGET_SPEED = 0.30


def _ratio(a: float, b: float) -> float:
    if a == b:
        return 1.0
    if a <= 0 or b <= 0:
        return float("inf")
    return max(a / b, b / a)


def figure_rows(name: str) -> list[str]:
    """One markdown row per figure component: hand-set, derived (low, nominal, high), ratio."""
    hand = simulated_robot(name).hydrodynamics()
    derived = twin_spec(f"twin:{name}").derived
    rows = []
    for field, fig in derived.figures.items():
        value = getattr(hand, field)
        given = value if isinstance(value, tuple) else (value,)
        for i, (h, lo, nom, hi) in enumerate(
            zip(given, fig.low, fig.nominal, fig.high, strict=True)
        ):
            label = field if len(given) == 1 else f"{field}[{i}]"
            ratio = _ratio(nom, h)
            ok = "yes" if ratio <= TARGET_FACTOR else "**no**"
            rows.append(
                f"| {name} | {label} | {h:.4g} | {lo:.4g} | {nom:.4g} | {hi:.4g} | "
                f"{ratio:.2f} | {ok} |"
            )
    return rows


def mixed_p99(descriptor: RobotDescriptor, hydro: HydroParams, seed: int) -> float:
    """99th percentile of the horizontal speed over a 5-minute mixed program [m/s]."""
    program = make_program("mixed", descriptor, duration=300.0, seed=seed)
    commands = program.commands(descriptor.sample_rate, descriptor.n_fins)
    motion = simulate_motion(descriptor, hydro, commands).motion
    vx, vy, _ = motion.planar_velocity()
    return float(np.percentile(np.hypot(vx, vy), 99))


def top_speed(descriptor: RobotDescriptor, hydro: HydroParams) -> float:
    """Cycle-mean surge speed of a 60 s run at the top gait [m/s]."""
    amp = max(f.amplitude_range[1] for f in descriptor.fins)
    freq = max(f.frequency_range[1] for f in descriptor.fins)
    return steady_speed(descriptor, hydro, amp=amp, freq=freq, seconds=60.0)


def speed_row(name: str, draws: int, seed: int) -> str:
    """Top and mixed-program speeds, hand-set against derived, and the draws' top-speed range."""
    robot = simulated_robot(name)
    descriptor, hand = robot.descriptor(), robot.hydrodynamics()
    spec = twin_spec(f"twin:{name}")
    nominal = spec.derived.nominal()
    top_h, top_d = top_speed(descriptor, hand), top_speed(descriptor, nominal)
    p99_h, p99_d = mixed_p99(descriptor, hand, seed), mixed_p99(descriptor, nominal, seed)
    rng = np.random.default_rng(seed)
    tops = [top_speed(descriptor, spec.derived.draw(rng)) for _ in range(draws)]
    length = descriptor.length
    return (
        f"| {name} | {top_h:.3f} ({top_h / length:.2f}) | {top_d:.3f} ({top_d / length:.2f}) | "
        f"{100 * (top_d / top_h - 1):+.1f} % | {p99_h:.3f} | {p99_d:.3f} | "
        f"{100 * (p99_d / p99_h - 1):+.1f} % | {min(tops) / length:.2f}–"
        f"{max(tops) / length:.2f} |"
    )


def timing_row(name: str, seed: int, minutes: float = 20.0) -> str:
    """Best-of-3 wall time of ``minutes`` of one recording: hand-set, then a twin draw."""
    robot = simulated_robot(name)
    descriptor, hand = robot.descriptor(), robot.hydrodynamics()
    twin = twin_spec(f"twin:{name}").derived.draw(np.random.default_rng(seed))
    program = make_program("mixed", descriptor, duration=60.0 * minutes, seed=seed)
    warm = make_program("mixed", descriptor, duration=5.0, seed=seed)
    best = []
    for hydro in (hand, twin):
        simulate_recording(descriptor, hydro, warm, seed=seed, recording_id="w", split=None)
        times = []
        for _ in range(3):
            start = time.perf_counter()
            simulate_recording(descriptor, hydro, program, seed=seed, recording_id="r", split=None)
            times.append(time.perf_counter() - start)
        best.append(min(times))
    factor = [60.0 * minutes / t for t in best]
    return f"| {name} | {best[0]:.2f} s ({factor[0]:.0f}×) | {best[1]:.2f} s ({factor[1]:.0f}×) |"


@app.command()
def main(
    robots: Annotated[list[str], typer.Argument(help="Built-in simulated robots.")],
    draws: Annotated[int, typer.Option(help="Randomised draws for the top-speed range.")] = 8,
    seed: Annotated[int, typer.Option(help="Seed of the mixed program and the draws.")] = 0,
    timing: Annotated[bool, typer.Option(help="Also time 20 minutes of one recording.")] = False,
) -> None:
    """Print the figures table and the speeds table (markdown)."""
    typer.echo("| robot | figure | hand-set | low | derived | high | ratio | within 2× |")
    typer.echo("|---|---|---|---|---|---|---|---|")
    for name in robots:
        for row in figure_rows(name):
            typer.echo(row)
    typer.echo("")
    typer.echo(
        "| robot | top speed hand-set [m/s] (BL/s) | derived | Δ | mixed p99 hand-set [m/s] "
        f"| derived | Δ | top speed over {draws} draws [BL/s] |"
    )
    typer.echo("|---|---|---|---|---|---|---|---|")
    for name in robots:
        typer.echo(speed_row(name, draws, seed))
    if timing:
        typer.echo("")
        typer.echo("| robot | 20 min hand-set (× real time) | 20 min twin draw |")
        typer.echo("|---|---|---|")
        for name in robots:
            typer.echo(timing_row(name, seed))


if __name__ == "__main__":
    app()
