"""How long refusing an unusable Ray address takes: the figures behind ``docs/compare.md``'s
promise that an address nothing answers at is refused within ``connect_timeout_s`` (Ray's own
connection retries for minutes), from the executor and from ``dadyn compare``.

Run with ``pytest benchmarks/test_executor_refusals.py --benchmark-enable -s``; each time is
printed and stored in the benchmark's ``extra_info``. The tests under ``tests/execution``
assert what is refused and how, never how fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from dadyn.cli import app
from dadyn.execution import ExecutorError
from dadyn_executors.ray import RayConfig, RayExecutor
from tests.compare.conftest import data_dirs
from tests.compare.toy import compare_args, runner

__all__ = ["data_dirs"]

UNREACHABLE = "127.0.0.1:1"
"""A port nothing listens on: the connection is refused at once."""


def test_refusing_an_unreachable_address(benchmark: Any) -> None:
    def refuse() -> None:
        executor = RayExecutor(RayConfig(address=UNREACHABLE, connect_timeout_s=2), workers=2)
        with pytest.raises(ExecutorError):
            executor.start()

    benchmark.pedantic(refuse, rounds=3, iterations=1)
    if benchmark.stats is not None:
        benchmark.extra_info["mean_s"] = benchmark.stats.stats.mean
        print(f"\nexecutor refuses {UNREACHABLE}: {benchmark.stats.stats.mean:.3f} s")


def test_dadyn_compare_refusing_an_unreachable_address(
    benchmark: Any, data_dirs: tuple[Path, Path], tmp_path: Path
) -> None:
    args = compare_args(data_dirs, tmp_path / "out", "--executor", "ray", "--ray-address",
                        UNREACHABLE)  # fmt: skip

    def refuse() -> None:
        res = runner.invoke(app, args, env={"COLUMNS": "200"})
        assert res.exit_code == 1 and "cannot reach a Ray cluster" in res.stderr

    benchmark.pedantic(refuse, rounds=1, iterations=1)
    if benchmark.stats is not None:
        benchmark.extra_info["mean_s"] = benchmark.stats.stats.mean
        print(f"\ndadyn compare refuses {UNREACHABLE}: {benchmark.stats.stats.mean:.3f} s")
