"""Progress without a terminal: plain lines at each stage's start and end, and the open stages'
state whenever the interval passes without a line (an injected clock: no real waiting)."""

from __future__ import annotations

import io

from rich.console import Console

from dadyn.cli.progress import PlainProgress, RichReporter


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _plain() -> tuple[PlainProgress, io.StringIO, Clock]:
    out = io.StringIO()
    clock = Clock()
    return PlainProgress(Console(file=out, width=200), interval=30.0, clock=clock), out, clock


def test_a_stage_prints_its_start_its_state_and_its_end() -> None:
    plain, out, clock = _plain()
    plain.start("autoencoder", 50)
    for _ in range(10):
        clock.now += 2.0
        plain.advance("autoencoder", "recon 0.12")
    plain.tick()
    assert out.getvalue().splitlines() == ["autoencoder: started (50)"]
    clock.now += 10.0
    plain.tick()
    assert out.getvalue().splitlines()[-1] == (
        "autoencoder: 10/50, 30s elapsed, about 2m00s left  recon 0.12"
    )
    clock.now += 29.0
    plain.tick()
    assert len(out.getvalue().splitlines()) == 2
    clock.now += 1.0
    plain.tick()
    assert len(out.getvalue().splitlines()) == 3
    plain.end("autoencoder")
    assert out.getvalue().splitlines()[-1] == "autoencoder: done (1m00s)"
    clock.now += 60.0
    plain.tick()
    assert out.getvalue().splitlines()[-1] == "autoencoder: done (1m00s)"


def test_the_reporter_draws_bars_on_a_terminal_and_lines_on_a_pipe() -> None:
    pipe = io.StringIO()
    reporter = RichReporter(Console(file=pipe, force_terminal=False, width=200))
    assert reporter.plain is not None and not reporter.enabled
    with reporter:
        reporter.start("cells", 3)
        reporter.advance("cells", {"AE source head RMSE vx": 0.0712})
        reporter.end("cells")
    assert pipe.getvalue().splitlines()[0] == "cells: started (3)"
    assert pipe.getvalue().splitlines()[-1].startswith("cells: done (")
    assert reporter.where() == "after training cells"
    terminal = RichReporter(Console(file=io.StringIO(), force_terminal=True))
    assert terminal.plain is None and terminal.enabled
    quiet = RichReporter(Console(file=io.StringIO(), force_terminal=False), quiet=True)
    assert quiet.plain is None and not quiet.enabled
