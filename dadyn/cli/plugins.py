"""``dadyn plugins list|show|doctor``: the installed plugins, without and with importing them."""

from __future__ import annotations

import difflib
import math
from types import UnionType
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import typer
from rich.markup import escape

from dadyn.cli.console import console
from dadyn.cli.errors import CliError
from dadyn.plugin_check import DEFAULT_TIMEOUT_S, check_plugins
from dadyn.registry import AUTOLOAD_ENV, GROUPS, PluginError, autoload_enabled, registry

plugins_app = typer.Typer(help="List, inspect and check plugins.", no_args_is_help=True)


@plugins_app.command("list")
def plugins_list(
    group: Annotated[
        str | None, typer.Argument(help=f"One of: {', '.join(GROUPS)}. All when omitted.")
    ] = None,
) -> None:
    """List installed plugins without importing them."""
    from rich.table import Table

    groups = [registry(group).kind] if group else list(GROUPS)
    table = Table(title="dadyn plugins")
    for col in ("group", "name", "distribution", "version", "target"):
        table.add_column(col)
    for g in groups:
        for info in registry(g).infos():
            dist = info.distribution or "(in memory)"
            table.add_row(g, info.name, dist, info.version, info.target)
    console.print(table)
    if not autoload_enabled():
        console.print(f"[yellow]entry-point discovery is off ({AUTOLOAD_ENV} is set)[/]")


def _find_group(name: str, group: str | None) -> str:
    if group:
        return registry(group).kind
    hits = [g for g in GROUPS if name in registry(g).names()]
    if len(hits) == 1:
        return hits[0]
    if len(hits) > 1:
        raise PluginError(f"{name!r} names plugins in {', '.join(hits)}; pass --group")
    everything = sorted({n for g in GROUPS for n in registry(g).names()})
    close = difflib.get_close_matches(name, everything, n=1, cutoff=0.6)
    hint = f". Did you mean {close[0]!r}?" if close else ""
    raise PluginError(
        f"unknown plugin {name!r}; installed: {', '.join(everything) or 'none'}{hint}"
    )


def type_text(annotation: Any) -> str:
    """A parameter's type as a user reads it: every allowed value of a ``Literal``
    (``'frequency' | 'speed-over-length'``), ``X | None`` for an optional one, the name of
    a class."""
    origin = get_origin(annotation)
    if origin is Literal:
        return " | ".join(repr(v) for v in get_args(annotation))
    if origin in (Union, UnionType):
        return " | ".join(type_text(a) for a in get_args(annotation))
    if origin is Annotated:
        return type_text(get_args(annotation)[0])
    if origin is not None:
        args = ", ".join(type_text(a) for a in get_args(annotation))
        return f"{getattr(origin, '__name__', str(origin))}[{args}]"
    if annotation is type(None):
        return "None"
    if annotation is Ellipsis:
        return "..."
    return getattr(annotation, "__name__", str(annotation))


@plugins_app.command("show")
def plugins_show(
    name: Annotated[str, typer.Argument(help="Plugin name.")],
    group: Annotated[str | None, typer.Option(help="Plugin group, when a name is shared.")] = None,
) -> None:
    """Import one plugin and show its class, documentation and Config."""
    from rich.table import Table

    kind = _find_group(name, group)
    cls = registry(kind).load(name)
    info = next(i for i in registry(kind).infos() if i.name == name)
    console.print(f"[bold]{name}[/] ({kind}) — {cls.__module__}.{cls.__qualname__}")
    console.print(f"distribution: {info.distribution or '(in memory)'} {info.version}")
    doc = (cls.__doc__ or "").strip().split("\n\n")[0]
    if doc:
        console.print(doc)
    table = Table(title=f"{cls.Config.__name__} parameters")
    for col in ("parameter", "type", "default", "description"):
        table.add_column(col)
    for field_name, field in cls.Config.model_fields.items():
        default = "(required)" if field.is_required() else repr(field.get_default())
        table.add_row(
            field_name,
            escape(type_text(field.annotation)),
            escape(default),
            escape(field.description or ""),
        )
    console.print(table)


@plugins_app.command("doctor")
def plugins_doctor(
    timeout: Annotated[
        float,
        typer.Option(
            help="Seconds each plugin's import may take before it is stopped and reported.",
        ),
    ] = DEFAULT_TIMEOUT_S,
) -> None:
    """Import every plugin in a child process and report those that are broken (exit 1 if
    any): one that hangs, exits or crashes at import fails in its own row."""
    if not math.isfinite(timeout) or timeout <= 0:
        raise CliError(f"--timeout must be a positive number of seconds, got {timeout:g}")
    from rich.table import Table

    table = Table(title="dadyn plugins doctor")
    for col in ("group", "name", "distribution", "status"):
        table.add_column(col)
    broken: list[str] = []
    for status in check_plugins(list(GROUPS), timeout):
        info = status.info
        table.add_row(
            info.group,
            info.name,
            info.distribution or "(in memory)",
            "[green]ok[/]" if status.ok else "[red]broken[/]",
        )
        if not status.ok:
            broken.append(status.error)
    console.print(table)
    if not autoload_enabled():
        console.print(f"[yellow]entry-point discovery is off ({AUTOLOAD_ENV} is set)[/]")
    for err in broken:
        typer.echo(f"broken: {err}", err=True)
    if broken:
        raise typer.Exit(1)
    console.print("all plugins load")
