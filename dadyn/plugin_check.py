"""Load plugins in a child process, so that one that hangs, exits or crashes at import is that
plugin's failure and not the caller's (``dadyn plugins doctor``).

One spawned process (the same interpreter, ``sys.path`` and environment) loads the plugins one
after another through the registry and reports each outcome over a pipe. A plugin that sends
no outcome within the timeout is stopped with its process; one whose import ends the process
(``os._exit``, a segfault) is named with its exit code or signal; the plugins after it are
loaded by a fresh process. In-memory registrations are checked here: they import nothing.
"""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Sequence
from multiprocessing.connection import Connection
from typing import Any

from dadyn.registry import PluginError, PluginInfo, PluginStatus, registry

__all__ = ["DEFAULT_TIMEOUT_S", "check_plugins"]

DEFAULT_TIMEOUT_S = 30.0
"""Seconds a plugin's import may take in ``dadyn plugins doctor`` before it is stopped."""


def _load_all(conn: Connection, targets: Sequence[tuple[str, str]]) -> None:
    """The child: load each (group, name), sending ``("start", i)`` before and
    ``("done", i, error)`` after (``error`` empty when it loaded)."""
    for index, (group, name) in enumerate(targets):
        conn.send(("start", index))
        try:
            registry(group).load(name)
        except PluginError as exc:
            conn.send(("done", index, str(exc)))
        except BaseException as exc:
            conn.send(("done", index, f"{type(exc).__name__}: {exc}"))
        else:
            conn.send(("done", index, ""))
    conn.close()


def _failed(info: PluginInfo, why: str) -> PluginStatus:
    return PluginStatus(
        info,
        False,
        f"{info.group} plugin {info.name!r} ({info.target}, from {info.distribution}) failed "
        f"to import: {why}",
    )


def _ended(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            return f"it killed the checking process with {signal.Signals(-code).name}"
        except ValueError:
            return f"it killed the checking process with signal {-code}"
    return f"it ended the checking process with exit code {code}"


def _run_child(
    infos: Sequence[PluginInfo], timeout_s: float
) -> tuple[dict[int, PluginStatus], int]:
    """Load ``infos`` in one child until one fails it; the statuses got, and how many of
    ``infos`` are settled (the rest go to the next child)."""
    ctx = multiprocessing.get_context("spawn")
    receive, send = ctx.Pipe(duplex=False)
    targets = [(i.group, i.name) for i in infos]
    proc = ctx.Process(target=_load_all, args=(send, targets), daemon=True)
    proc.start()
    send.close()
    statuses: dict[int, PluginStatus] = {}
    current: int | None = None
    try:
        while len(statuses) < len(infos):
            message: Any = receive.recv() if receive.poll(timeout_s) else None
            if message is None:
                at = len(statuses) if current is None else current
                why = f"it did not finish within {timeout_s:g} s and was stopped"
                statuses[at] = _failed(infos[at], why)
                return statuses, at + 1
            if message[0] == "start":
                current = message[1]
            else:
                index, error = message[1], message[2]
                statuses[index] = (
                    PluginStatus(infos[index], True)
                    if not error
                    else PluginStatus(infos[index], False, error)
                )
                current = None
    except EOFError:
        proc.join(5)
        at = len(statuses) if current is None else current
        statuses[at] = _failed(infos[at], _ended(proc.exitcode))
        return statuses, at + 1
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(5)
        receive.close()
    return statuses, len(infos)


def check_plugins(
    groups: Sequence[str], timeout_s: float = DEFAULT_TIMEOUT_S
) -> list[PluginStatus]:
    """Every plugin of ``groups`` loaded in child processes, each given ``timeout_s`` seconds:
    its status, in the registries' order."""
    infos = [info for g in groups for info in registry(g).infos()]
    statuses: dict[int, PluginStatus] = {}
    isolated = [k for k, info in enumerate(infos) if info.source != "memory"]
    for k, info in enumerate(infos):
        if info.source == "memory":
            try:
                registry(info.group).load(info.name)
            except PluginError as exc:
                statuses[k] = PluginStatus(info, False, str(exc))
            else:
                statuses[k] = PluginStatus(info, True)
    while isolated:
        got, settled = _run_child([infos[k] for k in isolated], timeout_s)
        statuses.update({isolated[j]: status for j, status in got.items()})
        isolated = isolated[settled:]
    return [statuses[k] for k in range(len(infos))]
