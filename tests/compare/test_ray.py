"""The ray executor: conformance, and a grid run on Ray gives the local executor's cells byte
for byte, skips finished cells on a rerun, and records a cell that raises while the others
finish. One Ray instance (2 CPUs) serves the whole module."""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
import ray

from dadyn.cli import app
from dadyn.run_folder import RunFolder
from dadyn.testing import check_executor, executor_job
from dadyn_executors.ray import RayConfig, RayExecutor
from tests.compare.toy import compare_args, runner
from tests.method.toy import toy_cli_args

pytestmark = pytest.mark.slow

CELL_FILES = ("results.csv", "results_per_recording.csv")


def _niceness() -> int:
    return os.nice(0)


def test_the_executor_starts_and_shuts_down_its_own_ray_instance() -> None:
    """...with its workers at this process's priority (Ray's default lowers it to 15)."""
    assert not ray.is_initialized()
    outcomes: list[tuple[int, Any]] = []
    with RayExecutor(RayConfig(), workers=1) as executor:
        assert ray.cluster_resources()["CPU"] == 1
        executor.run(executor_job, [(3, 0.0), (2, 0.0)], lambda i, o: outcomes.append((i, o)))
        nice: list[Any] = []
        executor.run(_niceness, [()], lambda i, o: nice.append(o))
    assert not ray.is_initialized()
    assert nice == [os.nice(0)]
    assert outcomes[0][0] == 0 and outcomes[0][1][0] == 9 and outcomes[0][1][2] == 1
    assert outcomes[1][0] == 1 and isinstance(outcomes[1][1], ValueError)


@pytest.fixture(scope="module")
def ray_session() -> Iterator[None]:
    """A local Ray instance the executors join (and leave running) instead of starting one."""
    ray.init(address="local", num_cpus=2, include_dashboard=False, logging_level=logging.ERROR)
    yield
    ray.shutdown()


KEYS = ["mmd-cnn-seed0", "none-cnn-seed0"]
"""The cells of the grid run both ways: the shared comparison's, on seed 0 only."""


def _compare(
    data_dirs, out: Path, executor: str, aligners: str = "mmd,none", seeds: int = 1
) -> Any:
    args = compare_args(data_dirs, out, "--executor", executor, aligners=aligners)
    args[args.index("--workers") + 1] = "2"
    args[args.index("--seeds") + 1] = str(seeds)
    return runner.invoke(app, args, env={"COLUMNS": "200"})


@pytest.fixture(scope="module")
def both(data_dirs, tmp_path_factory, ray_session) -> dict[str, Path]:
    """The shared grid run with ``--executor local --workers 2`` and ``--executor ray``."""
    root = tmp_path_factory.mktemp("executors")
    outs = {}
    for executor in ("local", "ray"):
        res = _compare(data_dirs, root / executor, executor)
        assert res.exit_code == 0, res.output
        assert "cells: 2 run, 0 rerun (config changed or incomplete), 0 skipped" in res.stdout
        outs[executor] = root / executor
    return outs


def test_ray_executor_conforms(ray_session) -> None:
    check_executor(RayExecutor, workers=2)


def test_ray_gives_the_local_executors_cells_byte_for_byte(both) -> None:
    for key in KEYS:
        for name in CELL_FILES:
            local = (both["local"] / "cells" / key / name).read_bytes()
            assert (both["ray"] / "cells" / key / name).read_bytes() == local, (key, name)
    for name in ("compare.csv", "paired.csv"):
        assert (both["ray"] / name).read_bytes() == (both["local"] / name).read_bytes()


def test_a_second_ray_run_skips_the_finished_cells(both, data_dirs) -> None:
    out = both["ray"]
    mtimes = {k: (out / "cells" / k / "results.json").stat().st_mtime_ns for k in KEYS}
    res = _compare(data_dirs, out, "ray")
    assert res.exit_code == 0, res.output
    assert "cells: 0 run, 0 rerun (config changed or incomplete), 2 skipped" in res.stdout
    assert {k: (out / "cells" / k / "results.json").stat().st_mtime_ns for k in KEYS} == mtimes


def test_a_cell_that_raises_is_recorded_failed_and_the_others_finish(
    both, data_dirs, tmp_path: Path
) -> None:
    out = tmp_path / "cmp"
    broken = out / "cells" / "none-cnn-seed1"
    broken.mkdir(parents=True)
    (broken / "checkpoints").write_text("a file where the checkpoint folder goes")
    res = _compare(data_dirs, out, "ray", aligners="none", seeds=2)
    assert res.exit_code == 1, res.output
    assert (
        "cells: 1 run, 0 rerun (config changed or incomplete), 0 skipped (finished), 1 failed"
        in (res.stdout)
    )
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "error: cell none-cnn-seed1 failed: FileExistsError: "
    ), res.stderr
    assert f"(traceback in {RunFolder(broken).traceback})" in lines[0]
    trace = RunFolder(broken).traceback.read_text()
    assert trace.startswith("Traceback (most recent call last):") and "FileExistsError" in trace
    payload = json.loads((out / "compare.json").read_text())
    assert {c["key"]: c["status"] for c in payload["cells"]} == {
        "none-cnn-seed0": "ran",
        "none-cnn-seed1": "failed",
    }
    for name in CELL_FILES:
        done = (out / "cells" / "none-cnn-seed0" / name).read_bytes()
        assert done == (both["local"] / "cells" / "none-cnn-seed0" / name).read_bytes()


def test_dadyn_curve_on_ray_gives_the_local_curve(data_dirs, tmp_path: Path, ray_session) -> None:
    curves = {}
    for executor in ("local", "ray"):
        out = tmp_path / executor
        args = [
            "curve", *toy_cli_args(data_dirs, out), "--minutes", "0,0.3", "--seeds", "1",
            "--rows", "paper", "--workers", "2", "--executor", executor,
        ]  # fmt: skip
        res = runner.invoke(app, args, env={"COLUMNS": "200"})
        assert res.exit_code == 0, res.output
        assert "cells: 2 run, 0 skipped" in res.stdout
        curves[executor] = (out / "curve.csv").read_bytes()
    assert curves["ray"] == curves["local"]
    assert len(pd.read_csv(tmp_path / "ray" / "curve.csv")) > 0
