"""Ray's overhead per cell against the local executor, on the same cells at the same workers.

Run: ``.venv/bin/python -m benchmarks.executor_overhead`` (``--help`` for the options). Not a
pytest-benchmark test (``make bench`` does not collect it): it times two whole grids and
reports their ratio, which no timed unit test should assert.

The cells are real ones: the built-in U-CAT → Micro-CAT pair on its simulated data (read from
the cache, which the first load fills), paper settings but ``--epochs`` epochs, aligners
``mmd`` and ``none`` × ``--seeds`` seeds. Each repeat runs the grid into a fresh folder with
``--executor local`` and with ``--executor ray`` (a local Ray instance of ``--workers`` CPUs,
started and shut down as ``dadyn compare`` does; with ``--nodes N``, a cluster of N one-CPU
nodes on this machine joined by address, as on a real cluster), in alternating order, and
times the ``cells`` stage alone (from the reporter's events: after Ray is up, before the
analysis). Per repeat:

- overhead per cell = (ray wall − local wall) / cells,
- relative to the mean cell time (each cell's own ``wall_time_s`` under the local executor),

and the medians over repeats are printed, with Ray's start-up and shut-down time beside them
(paid once per command, not per cell), and whether every cell's ``results.csv`` and
``results_per_recording.csv`` are byte-identical under both executors.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from dadyn.compare import CompareGrid, plan, run_compare
from dadyn.compare.plan import Cell, cell_dir
from dadyn.experiment import ExperimentConfig, load_dataset


class StageClock:
    """A reporter that keeps the wall time between a stage's start and end."""

    def __init__(self) -> None:
        self.started: dict[str, float] = {}
        self.walls: dict[str, float] = {}

    def start(self, stage: str, total: int) -> None:
        self.started[stage] = time.perf_counter()

    def advance(self, stage: str, metrics: dict[str, float] | None = None) -> None:
        pass

    def end(self, stage: str) -> None:
        self.walls[stage] = time.perf_counter() - self.started[stage]


def _cells(epochs: int, seeds: int) -> list[Cell]:
    base = ExperimentConfig().model_dump(mode="json")
    base["train"]["epochs"] = epochs
    return plan(CompareGrid(base=base, aligners=("mmd", "none"), seeds=seeds))


def _run(
    cells: list[Cell], out: Path, executor: str, workers: int, address: str | None = None
) -> dict[str, float]:
    clock = StageClock()
    started = time.perf_counter()
    params = {"address": address} if executor == "ray" and address else None
    result = run_compare(
        cells, out, workers=workers, reporter=clock, executor=executor, executor_params=params
    )
    total = time.perf_counter() - started
    if result.errors:
        raise SystemExit(f"{executor}: cells failed: {result.errors}")
    walls = [
        json.loads((cell_dir(out, c) / "results.json").read_text())["wall_time_s"] for c in cells
    ]
    return {"cells": clock.walls["cells"], "total": total, "mean_cell": statistics.mean(walls)}


def _identical(cells: list[Cell], one: Path, other: Path) -> bool:
    """Whether every cell's result files hold the same bytes in both comparison folders."""
    return all(
        (cell_dir(one, c) / name).read_bytes() == (cell_dir(other, c) / name).read_bytes()
        for c in cells
        for name in ("results.csv", "results_per_recording.csv")
    )


@contextlib.contextmanager
def _cluster(nodes: int) -> Iterator[str | None]:
    """The address of a Ray cluster of ``nodes`` one-CPU nodes on this machine (a head and
    ``nodes`` − 1 workers, ``ray.cluster_utils.Cluster``, workers at niceness 0 as a local
    instance's); None for ``nodes`` 0: each Ray run starts its own local instance."""
    if nodes == 0:
        yield None
        return
    from ray.cluster_utils import Cluster

    cluster = Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 1, "_system_config": {"worker_niceness": 0}},
    )
    try:
        for _ in range(nodes - 1):
            cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        yield cluster.address
    finally:
        cluster.shutdown()


def measure(epochs: int, seeds: int, workers: int, repeats: int, nodes: int = 0) -> dict[str, Any]:
    """Time the grid ``repeats`` times with each executor (Ray on a cluster of ``nodes``
    nodes when not 0); per-repeat figures and medians."""
    cells = _cells(epochs, seeds)
    load_dataset(cells[0].config)
    rows, identical = [], []
    with (
        tempfile.TemporaryDirectory(prefix="dadyn-executor-bench-") as tmp,
        _cluster(nodes) as address,
    ):
        for k in range(repeats):
            order = ("local", "ray") if k % 2 == 0 else ("ray", "local")
            got = {ex: _run(cells, Path(tmp) / f"{ex}-{k}", ex, workers, address) for ex in order}
            local, ray = got["local"], got["ray"]
            same = _identical(cells, Path(tmp) / f"local-{k}", Path(tmp) / f"ray-{k}")
            per_cell = (ray["cells"] - local["cells"]) / len(cells)
            rows.append(
                {
                    "local_s": local["cells"],
                    "ray_s": ray["cells"],
                    "mean_cell_s": local["mean_cell"],
                    "overhead_per_cell_s": per_cell,
                    "overhead_rel": per_cell / local["mean_cell"],
                    "ray_start_stop_s": (ray["total"] - ray["cells"])
                    - (local["total"] - local["cells"]),
                }
            )
            shown = {n: round(v, 4) for n, v in rows[-1].items()}
            print(json.dumps({"repeat": k, **shown, "identical_results": same}))
            identical.append(same)
    medians = {name: statistics.median(r[name] for r in rows) for name in rows[0]}
    return {
        "cells": len(cells),
        "workers": workers,
        "nodes": nodes,
        "epochs": epochs,
        "identical_results": all(identical),
        "medians": medians,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--epochs", type=int, default=2, help="epochs per cell (default 2)")
    parser.add_argument("--seeds", type=int, default=2, help="seeds per aligner (default 2)")
    parser.add_argument("--workers", type=int, default=2, help="cells at once (default 2)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats (default 3)")
    parser.add_argument(
        "--nodes",
        type=int,
        default=0,
        help="run Ray on a cluster of this many one-CPU nodes on this machine, joined by "
        "address (default 0: a local Ray instance per run)",
    )
    args = parser.parse_args()
    summary = measure(args.epochs, args.seeds, args.workers, args.repeats, args.nodes)
    m = summary["medians"]
    print(json.dumps(summary, indent=2))
    print(
        f"{summary['cells']} cells, {args.workers} workers, {args.epochs} epochs: mean cell "
        f"{m['mean_cell_s']:.1f} s; local {m['local_s']:.1f} s, ray {m['ray_s']:.1f} s; Ray's "
        f"overhead {m['overhead_per_cell_s']:+.2f} s per cell = {m['overhead_rel']:+.1%} of a "
        f"cell (medians of {args.repeats}); Ray start + stop {m['ray_start_stop_s']:.1f} s; "
        f"cell results {'identical' if summary['identical_results'] else 'DIFFERENT'}"
    )


if __name__ == "__main__":
    main()
