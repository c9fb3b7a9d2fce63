"""A Ray address that accepts TCP but is no Ray head fails fast, in one line, before Ray
connects (issue 25 item 5)."""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import pytest

from dadyn.execution import ExecutorError
from dadyn_executors.ray import RayConfig, RayExecutor, check_reachable

SETTINGS_FRAME = b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"


@contextmanager
def _server(reply: Callable[[socket.socket], None]) -> Iterator[str]:
    """A TCP server on localhost that hands each connection to ``reply``; its address."""
    listener = socket.create_server(("127.0.0.1", 0))
    stop = threading.Event()
    held: list[socket.socket] = []

    def serve() -> None:
        listener.settimeout(0.1)
        while not stop.is_set():
            try:
                conn, _ = listener.accept()
            except TimeoutError:
                continue
            held.append(conn)
            reply(conn)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"127.0.0.1:{listener.getsockname()[1]}"
    finally:
        stop.set()
        thread.join()
        for conn in held:
            conn.close()
        listener.close()


def _silent(conn: socket.socket) -> None:
    """Accept and say nothing (a service waiting for its own protocol)."""


def _http1(conn: socket.socket) -> None:
    conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
    conn.close()


def _http2(conn: socket.socket) -> None:
    conn.sendall(SETTINGS_FRAME)


@pytest.mark.parametrize("reply", [_silent, _http1], ids=["silent", "http1"])
def test_a_service_that_is_no_ray_head_is_refused_in_one_line(reply) -> None:
    with _server(reply) as address, pytest.raises(ExecutorError) as info:
        check_reachable(address, 0.5)
    assert str(info.value) == (
        f"{address} accepts connections but is no Ray cluster's head (no gRPC answer within "
        "0.5 s); give the address `ray start --head` printed (HOST:6379 by default), not "
        "another service's port"
    )


def test_a_grpc_server_passes_the_check() -> None:
    with _server(_http2) as address:
        check_reachable(address, 2.0)


def test_the_executor_never_hands_such_an_address_to_ray(monkeypatch) -> None:
    ray = pytest.importorskip("ray")

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("ray.init was called")

    monkeypatch.setattr(ray, "init", never)
    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    with _server(_silent) as address:
        executor = RayExecutor(RayConfig(address=address, connect_timeout_s=0.5), workers=1)
        with pytest.raises(ExecutorError, match="is no Ray cluster's head"):
            executor.start()
