"""``ray``: the jobs as Ray tasks, on a local Ray instance or on a cluster dadyn joins.

Ray is imported only when the executor is built, so that the plugin lists and loads without
it; building it without Ray says how to install it.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import socket
from collections.abc import Callable, Sequence
from typing import Any

from pydantic import Field

from dadyn.execution import Executor, ExecutorError, Job, OnDone, one_thread
from dadyn.plugin import PluginConfig

START_A_CLUSTER = (
    "start one with `ray start --head` on the head node (it prints the address, HOST:6379), "
    "or leave out --ray-address to start a local Ray instance"
)


class RayConfig(PluginConfig):
    """Where the Ray tasks run."""

    address: str | None = Field(
        default=None,
        description="HOST:PORT (or ray://HOST:PORT) of a running Ray cluster's head to join; "
        "None starts a local Ray instance with `workers` CPUs",
    )
    connect_timeout_s: float = Field(
        default=5.0, gt=0, description="seconds to wait for the cluster's address to answer"
    )


LOCAL_WORKER_NICENESS = 0
"""The niceness of a local instance's workers: the dadyn process's own, as the local
executor's workers have. Ray's default (15) lets any other job on the machine take the CPU
from the cells: on the shared 2-core machine, beside a running ``dadyn compare``, four cells
took 1011 s under Ray against 56 s under the local pool."""


def _call(fn: Callable[..., Any], job: Job) -> Any:
    """One job in a Ray worker process, on one torch thread."""
    one_thread()
    return fn(*job)


def _host_port(address: str) -> tuple[str, int]:
    """``HOST:PORT`` of ``address`` (a ``ray://`` prefix allowed), or an error saying how to
    write it."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit():
        raise ExecutorError(
            f"--ray-address {address!r} is not HOST:PORT; give the head node's address, "
            "e.g. --ray-address 10.0.0.1:6379"
        )
    return host, int(port)


_HTTP2_HELLO = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"
"""The HTTP/2 client preface and an empty SETTINGS frame: what a gRPC client opens with."""


def _answers_grpc(conn: socket.socket, timeout_s: float) -> bool:
    """Whether the server on ``conn`` speaks HTTP/2, as a Ray head's GCS (a gRPC server)
    does: its first frame, within ``timeout_s``, is a SETTINGS frame on stream 0."""
    conn.settimeout(timeout_s)
    try:
        conn.sendall(_HTTP2_HELLO)
        head = b""
        while len(head) < 9:
            chunk = conn.recv(9 - len(head))
            if not chunk:
                return False
            head += chunk
    except OSError:
        return False
    return head[3] == 0x04 and head[5:9] == b"\x00\x00\x00\x00"


def check_reachable(address: str, timeout_s: float) -> None:
    """Refuse, within about ``2 × timeout_s`` seconds, a cluster address nothing answers at,
    or where something answers that is no Ray head (no gRPC server): Ray itself retries for
    half a minute or more, printing its own log lines."""
    host, port = _host_port(address)
    try:
        conn = socket.create_connection((host, port), timeout=timeout_s)
    except OSError as exc:
        why = "no answer" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise ExecutorError(
            f"cannot reach a Ray cluster at {address} ({why} within {timeout_s:g} s); "
            f"{START_A_CLUSTER}"
        ) from None
    with conn:
        if not _answers_grpc(conn, timeout_s):
            raise ExecutorError(
                f"{address} accepts connections but is no Ray cluster's head (no gRPC answer "
                f"within {timeout_s:g} s); give the address `ray start --head` printed "
                "(HOST:6379 by default), not another service's port"
            )


def _cause(exc: BaseException) -> BaseException:
    """The exception a task raised, out of Ray's wrapper (which repeats its traceback)."""
    from ray.exceptions import RayTaskError

    cause = getattr(exc, "cause", None)
    return cause if isinstance(exc, RayTaskError) and isinstance(cause, BaseException) else exc


class RayExecutor(Executor):
    """Runs each job as a Ray task of one CPU.

    Without ``address``, :meth:`start` starts a new local Ray instance of ``workers`` CPUs
    (one per core by default; no dashboard; ``RAY_ADDRESS`` ignored) and :meth:`close` shuts
    it down; with ``address`` it joins that cluster, where ``workers`` (default: the
    cluster's CPUs) caps the tasks in flight. A process already connected to Ray (a
    notebook, a test session) keeps its connection: the executor neither starts nor shuts
    it down.
    """

    name = "ray"
    Config = RayConfig

    def __init__(self, config: RayConfig, *, workers: int | None = None) -> None:
        super().__init__(config, workers=workers)
        if importlib.util.find_spec("ray") is None:
            raise ExecutorError(
                "--executor ray needs Ray, which is not installed: pip install 'dadyn[ray]'"
            )
        self.address = config.address
        self.timeout_s = config.connect_timeout_s
        self._started = False

    def start(self) -> None:
        import ray

        if ray.is_initialized():
            return
        quiet = {"include_dashboard": False, "logging_level": logging.ERROR}
        if self.address is None:
            ray.init(
                address="local",
                num_cpus=self.workers or os.cpu_count() or 1,
                _system_config={"worker_niceness": LOCAL_WORKER_NICENESS},
                **quiet,
            )
        else:
            check_reachable(self.address, self.timeout_s)
            try:
                ray.init(address=self.address, **quiet)
            except (ConnectionError, RuntimeError, TimeoutError) as exc:
                raise ExecutorError(
                    f"cannot join the Ray cluster at {self.address}: {exc}; {START_A_CLUSTER}"
                ) from exc
        self._started = True

    def close(self) -> None:
        if self._started:
            import ray

            ray.shutdown()
            self._started = False

    def slots(self, n_jobs: int) -> int:
        if self.workers is None and self.address is not None:
            import ray

            cpus = int(ray.cluster_resources().get("CPU", 1)) if ray.is_initialized() else 1
            return max(1, min(n_jobs, cpus))
        return super().slots(n_jobs)

    def run(self, fn: Callable[..., Any], jobs: Sequence[Job], on_done: OnDone) -> None:
        import ray

        if not jobs:
            return
        if not ray.is_initialized():
            raise ExecutorError(
                "start the ray executor before run: use it as a context manager (with executor:)"
            )
        task = ray.remote(num_cpus=1)(_call)
        waiting = iter(enumerate(jobs))
        flying: dict[Any, int] = {}

        def submit() -> None:
            item = next(waiting, None)
            if item is not None:
                flying[task.remote(fn, item[1])] = item[0]

        for _ in range(self.slots(len(jobs))):
            submit()
        while flying:
            [ref], _ = ray.wait(list(flying), num_returns=1)
            index = flying.pop(ref)
            try:
                outcome = ray.get(ref)
            except Exception as exc:
                outcome = _cause(exc)
            submit()
            on_done(index, outcome)
