"""Multi-node Ray for real: a two-node cluster on this machine (``ray.cluster_utils.Cluster``,
one CPU a node), joined by address as ``docs/compare.md``'s recipe does, runs the tasks on both
nodes, gives the local executor's cells byte for byte with a shared ``--out`` and cache, and a
worker killed mid-job is retried by Ray or, killed every time, reported as that job's failure."""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import ray
from ray.cluster_utils import Cluster

from dadyn.cli import app
from dadyn_executors.ray import RayConfig, RayExecutor
from tests.compare.toy import compare_args, runner

pytestmark = pytest.mark.slow

KEYS = ("mmd-cnn-seed0", "none-cnn-seed0")
CELL_FILES = ("results.csv", "results_per_recording.csv")


@pytest.fixture(scope="module")
def cluster() -> Iterator[Cluster]:
    """A head and one worker node of one CPU each, with Ray's token authentication on (Ray
    2.61's default, ``RAY_AUTH_MODE`` unset); the driver (this process) not connected."""
    assert not ray.is_initialized()
    nodes = Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 1, "_system_config": {"worker_niceness": 0}},
    )
    nodes.add_node(num_cpus=1)
    nodes.wait_for_nodes()
    yield nodes
    if ray.is_initialized():
        ray.shutdown()
    nodes.shutdown()


def _node_after(seconds: float) -> str:
    """The id of the node a task ran on, after holding its CPU for ``seconds``."""
    time.sleep(seconds)
    return ray.get_runtime_context().get_node_id()


def test_the_tasks_run_on_both_nodes(cluster: Cluster) -> None:
    outcomes: dict[int, Any] = {}
    with RayExecutor(RayConfig(address=cluster.address)) as executor:
        assert executor.slots(8) == 2
        executor.run(_node_after, [(2.0,), (2.0,)], outcomes.__setitem__)
        alive = {n["NodeID"] for n in ray.nodes() if n["Alive"]}
    assert not ray.is_initialized()
    assert set(outcomes.values()) == alive and len(alive) == 2


def _dies_once(marker: str) -> int:
    """Kill this worker process the first time (as an OOM kill or a lost node would), then
    return its pid."""
    if not os.path.exists(marker):
        Path(marker).write_text("died once")
        os._exit(1)
    return os.getpid()


def _always_dies() -> None:
    os._exit(1)


def test_a_worker_killed_mid_job_is_retried_or_reported(cluster: Cluster, tmp_path: Path) -> None:
    outcomes: dict[int, Any] = {}
    marker = tmp_path / "died"
    with RayExecutor(RayConfig(address=cluster.address)) as executor:
        executor.run(_dies_once, [(str(marker),)], outcomes.__setitem__)
        executor.run(_always_dies, [()], lambda i, o: outcomes.__setitem__(i + 1, o))
    assert marker.read_text() == "died once" and isinstance(outcomes[0], int)
    assert isinstance(outcomes[1], ray.exceptions.WorkerCrashedError), outcomes[1]
    assert "\n" not in str(outcomes[1])


def _compare(data_dirs, out: Path, cache: Path, *executor: str) -> Any:
    args = compare_args(data_dirs, out, "--cache-dir", str(cache), *executor)
    args[args.index("--workers") + 1] = "2"
    args[args.index("--seeds") + 1] = "1"
    return runner.invoke(app, args, env={"COLUMNS": "200"})


def test_a_grid_on_the_two_node_cluster_gives_the_local_executors_bytes(
    cluster: Cluster, data_dirs, tmp_path: Path
) -> None:
    cache = tmp_path / "cache"
    outs = {"local": tmp_path / "local", "ray": tmp_path / "ray"}
    res = _compare(data_dirs, outs["local"], cache, "--executor", "local")
    assert res.exit_code == 0, res.output
    ray_args = ("--executor", "ray", "--ray-address", cluster.address)
    res = _compare(data_dirs, outs["ray"], cache, *ray_args)
    assert res.exit_code == 0, res.output
    assert "cells: 2 run, 0 rerun (config changed or incomplete), 0 skipped" in res.stdout
    for key in KEYS:
        for name in CELL_FILES:
            want = (outs["local"] / "cells" / key / name).read_bytes()
            assert (outs["ray"] / "cells" / key / name).read_bytes() == want, (key, name)
    for name in ("compare.csv", "paired.csv"):
        assert (outs["ray"] / name).read_bytes() == (outs["local"] / name).read_bytes()
    again = _compare(data_dirs, outs["ray"], cache, *ray_args)
    assert "cells: 0 run, 0 rerun (config changed or incomplete), 2 skipped" in again.stdout
    assert not ray.is_initialized()
