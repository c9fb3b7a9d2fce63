"""Import speed: samples (source rows or bag messages) per second, for CSV, Parquet and a bag.

Inputs: a 100 000-row lab log at 100 Hz (1000 s, 23 columns; CSV and Parquet) and a ROS 2 bag
of the same 1000 s (100 000 IMU messages, plus poses, pressure and fin commands: 155 000
messages). Each import reads, checks, resamples to 50 Hz, derives labels from the poses and
writes the Parquet recording, sidecar and report. Run with
``pytest benchmarks/test_import_speed.py --benchmark-enable``; the figures are printed and
stored in the benchmark's ``extra_info``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest

from dadyn.importers import import_log
from tests.importers.factory import BAG_MAPPING, LAB_MAPPING, BagSpec, lab_log, write_bag

ROWS = 100_000


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("import-speed")
    frame = lab_log(ROWS)
    frame.to_csv(root / "log.csv", index=False)
    frame.to_parquet(root / "log.parquet", index=False)
    write_bag(root / "bag", 2, BagSpec(seconds=ROWS / 100.0))
    (root / "lab.toml").write_text(LAB_MAPPING)
    (root / "bag.toml").write_text(BAG_MAPPING)
    return root


@pytest.mark.parametrize(
    ("kind", "name", "mapping"),
    [("csv", "log.csv", "lab.toml"), ("parquet", "log.parquet", "lab.toml"),
     ("rosbag", "bag", "bag.toml")],
    ids=["csv", "parquet", "rosbag2"],
)  # fmt: skip
def test_import_speed(benchmark: Any, inputs: Path, kind: str, name: str, mapping: str) -> None:
    times: list[float] = []
    rows: list[int] = []

    def run() -> None:
        start = time.perf_counter()
        result = import_log(
            kind,  # type: ignore[arg-type]
            inputs / name,
            inputs / mapping,
            inputs / f"out-{kind}",
            force=True,
        )
        times.append(time.perf_counter() - start)
        rows.append(result.report.rows_in)

    benchmark.pedantic(run, rounds=3, iterations=1, warmup_rounds=0)
    rate = rows[0] / min(times)
    benchmark.extra_info.update(samples=rows[0], best_s=min(times), samples_per_s=rate)
    print(f"\n{kind}: {rows[0]} samples in {min(times):.2f} s = {rate:,.0f} samples/s")
    assert rows[0] >= ROWS
