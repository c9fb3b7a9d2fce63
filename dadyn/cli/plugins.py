"""``dadyn plugins list|show|doctor``: the installed plugins, without and with importing them."""

from __future__ import annotations

import difflib
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from dadyn.cli.console import console
from dadyn.registry import AUTOLOAD_ENV, GROUPS, PluginError, autoload_enabled, registry

plugins_app = typer.Typer(help="List, inspect and check plugins.", no_args_is_help=True)


@plugins_app.command("list")
def plugins_list(
    group: Annotated[
        str | None, typer.Argument(help=f"One of: {', '.join(GROUPS)}. All when omitted.")
    ] = None,
) -> None:
    """List installed plugins without importing them."""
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


@plugins_app.command("show")
def plugins_show(
    name: Annotated[str, typer.Argument(help="Plugin name.")],
    group: Annotated[str | None, typer.Option(help="Plugin group, when a name is shared.")] = None,
) -> None:
    """Import one plugin and show its class, documentation and Config."""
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
        ann = getattr(field.annotation, "__name__", str(field.annotation))
        table.add_row(field_name, escape(ann), escape(default), escape(field.description or ""))
    console.print(table)


@plugins_app.command("doctor")
def plugins_doctor() -> None:
    """Import every plugin and report those that are broken (exit 1 if any)."""
    table = Table(title="dadyn plugins doctor")
    for col in ("group", "name", "distribution", "status"):
        table.add_column(col)
    broken: list[str] = []
    for g in GROUPS:
        for status in registry(g).doctor():
            info = status.info
            table.add_row(
                g,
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
