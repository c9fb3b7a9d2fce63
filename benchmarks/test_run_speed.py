"""A whole `dadyn run` on the built-in robots with few epochs (simulated data cached first).

Run: ``.venv/bin/pytest benchmarks/test_run_speed.py --benchmark-enable``. The default run (paper
settings, 50 epochs) is timed by ``time make run``; this benchmark keeps the same pipeline at
2 epochs so it can be repeated.
"""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.experiment import ExperimentConfig, load_dataset

runner = CliRunner()


def test_dadyn_run_two_epochs(benchmark, tmp_path: Path) -> None:
    load_dataset(ExperimentConfig())
    out = tmp_path / "run"

    def run() -> None:
        res = runner.invoke(app, ["run", "--epochs", "2", "--out", str(out), "--force", "--quiet"])
        assert res.exit_code == 0, res.output

    benchmark.pedantic(run, rounds=1, iterations=1)
