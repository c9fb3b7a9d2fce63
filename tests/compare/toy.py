"""The shared comparison's command line and cells."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from typer.testing import CliRunner

from dadyn.compare import CompareGrid
from dadyn.experiment import ExperimentConfig

runner = CliRunner()

KEYS = ["mmd-cnn-seed0", "mmd-cnn-seed1", "none-cnn-seed0", "none-cnn-seed1"]
"""The cells of the shared comparison."""


def compare_args(data_dirs, out: Path, *extra: str, aligners: str = "mmd,none") -> list[str]:
    """``dadyn compare`` on the toy robots into ``out``, one worker, quiet."""
    return [
        "compare",
        "--source", "ucat",
        "--target", "microcat",
        "--aligners", aligners,
        "--encoders", "cnn",
        "--seeds", "2",
        "--epochs", "1",
        "--out", str(out),
        "--workers", "1",
        "--quiet",
        "-o", f"source.params.data_dir={data_dirs[0]}",
        "-o", f"target.params.data_dir={data_dirs[1]}",
        "-o", "train.batch_size=128",
        *extra,
    ]  # fmt: skip


def toy_grid(data_dirs, **kw: Any) -> CompareGrid:
    """A grid on the default config over the toy robots' data folders (``kw``: the rest)."""
    base = ExperimentConfig().model_dump(mode="json")
    base["source"]["params"] = {"data_dir": str(data_dirs[0])}
    base["target"]["params"] = {"data_dir": str(data_dirs[1])}
    return CompareGrid(base=base, **kw)
