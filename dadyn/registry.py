"""Entry-point registries: robots, encoders, aligners, probes, scalers, executors and row sets.

Names are listed from package metadata without importing anything; a plugin is imported when it
is asked for. Built-in plugins are found exactly as a third party's are: through the entry points
in their distribution's metadata. An in-memory :meth:`Registry.register` serves tests and
notebooks; ``DADYN_DISABLE_PLUGIN_AUTOLOAD=1`` switches entry-point discovery off.
"""

from __future__ import annotations

import difflib
import importlib
import os
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from typing import Any, Literal

from pydantic import ValidationError

from dadyn.errors import DadynError, validation_message
from dadyn.plugin import Plugin, PluginConfig, contract_problems

AUTOLOAD_ENV = "DADYN_DISABLE_PLUGIN_AUTOLOAD"

GROUPS: dict[str, tuple[str, str]] = {
    "robots": ("dadyn.robots", "dadyn.robot:Robot"),
    "encoders": ("dadyn.encoders", "dadyn.models.encoder:Encoder"),
    "aligners": ("dadyn.aligners", "dadyn.models.aligner:Aligner"),
    "probes": ("dadyn.probes", "dadyn.models.probe:Probe"),
    "scalers": ("dadyn.scalers", "dadyn.data.scaler:Scaler"),
    "executors": ("dadyn.executors", "dadyn.execution.executor:Executor"),
    "rows": ("dadyn.rows", "dadyn.experiment.row_set:RowSet"),
    "presets": ("dadyn.presets", "dadyn.preset:Preset"),
    "formats": ("dadyn.formats", "dadyn.importers.format:InputFormat"),
}
"""Registry name → (entry-point group, interface every plugin of the group derives from)."""


class PluginError(DadynError):
    """Base of the registry's errors: an unknown, clashing, broken or misconfigured plugin."""


class UnknownPluginError(PluginError, KeyError):
    """No plugin of that name is installed in the group."""

    def __str__(self) -> str:
        return str(self.args[0])


class DuplicatePluginError(PluginError):
    """Two distributions register the same name in one group."""


class PluginLoadError(PluginError):
    """A plugin failed to import or breaks the plugin contract."""


class PluginConfigError(PluginError):
    """A plugin's parameters do not validate against its ``Config``."""


@dataclass(frozen=True)
class PluginInfo:
    """What is known of a plugin without importing it."""

    group: str
    name: str
    target: str
    distribution: str
    version: str
    source: Literal["entry-point", "memory"]


@dataclass(frozen=True)
class PluginStatus:
    """The outcome of loading one plugin (for ``dadyn plugins doctor``)."""

    info: PluginInfo
    ok: bool
    error: str = ""


def autoload_enabled() -> bool:
    """Whether entry points are discovered (``DADYN_DISABLE_PLUGIN_AUTOLOAD`` unset or 0)."""
    return os.environ.get(AUTOLOAD_ENV, "").strip().lower() in ("", "0", "false", "no")


def _dist_of(ep: EntryPoint) -> tuple[str, str]:
    dist = getattr(ep, "dist", None)
    if dist is None:
        return ("<unknown>", "")
    return (dist.metadata["Name"] or "<unknown>", dist.version or "")


def _import_target(target: str) -> Any:
    module, _, attr = target.partition(":")
    obj: Any = importlib.import_module(module)
    for part in filter(None, attr.split(".")):
        obj = getattr(obj, part)
    return obj


def _import_failure(exc: BaseException) -> str:
    """What went wrong while importing a plugin, in words.

    A plugin module that calls ``sys.exit`` or raises ``KeyboardInterrupt`` at import would
    otherwise end the whole command (``dadyn plugins doctor`` among them) without a word.
    """
    if isinstance(exc, SystemExit):
        return f"it called sys.exit({exc.code!r}) at import"
    if isinstance(exc, KeyboardInterrupt):
        return "it raised KeyboardInterrupt at import"
    return f"{type(exc).__name__}: {exc}"


class Registry:
    """The plugins of one group.

    Parameters
    ----------
    kind
        The registry name: one of :data:`GROUPS` (``"robots"``, ``"encoders"``, ...).
    """

    def __init__(self, kind: str) -> None:
        if kind not in GROUPS:
            raise ValueError(f"unknown plugin group {kind!r}; groups: {', '.join(GROUPS)}")
        self.kind = kind
        self.group, self._base_target = GROUPS[kind]
        self._memory: dict[str, type] = {}
        self._loaded: dict[str, type] = {}

    def _entry_points(self) -> dict[str, list[tuple[PluginInfo, EntryPoint]]]:
        found: dict[str, list[tuple[PluginInfo, EntryPoint]]] = {}
        if not autoload_enabled():
            return found
        seen: set[tuple[str, str, str]] = set()
        for ep in entry_points(group=self.group):
            dist, version = _dist_of(ep)
            key = (ep.name, dist, ep.value)
            if key in seen:
                continue
            seen.add(key)
            info = PluginInfo(self.kind, ep.name, ep.value, dist, version, "entry-point")
            found.setdefault(ep.name, []).append((info, ep))
        return found

    def infos(self) -> list[PluginInfo]:
        """Every plugin of the group, sorted by name, without importing any of them.

        A name registered twice is listed once per registration, so that listing shows the
        clash that loading reports.
        """
        rows = [info for entries in self._entry_points().values() for info, _ in entries]
        rows += [
            PluginInfo(self.kind, name, f"{cls.__module__}:{cls.__qualname__}", "", "", "memory")
            for name, cls in self._memory.items()
        ]
        return sorted(rows, key=lambda i: (i.name, i.distribution))

    def names(self) -> list[str]:
        """The installed plugin names of the group, sorted."""
        return sorted({i.name for i in self.infos()})

    def register(self, cls: type, name: str | None = None) -> type:
        """Add a plugin class in memory (tests, notebooks). Usable as a decorator."""
        name = name or getattr(cls, "name", None)
        if not isinstance(name, str) or not name:
            raise PluginLoadError(f"cannot register {cls!r} in {self.kind}: it has no 'name'")
        if name in self._memory:
            raise DuplicatePluginError(
                f"{self.kind} plugin {name!r} is already registered in memory "
                f"({self._memory[name].__module__}:{self._memory[name].__qualname__})"
            )
        installed = self._entry_points().get(name)
        if installed:
            raise DuplicatePluginError(
                f"{self.kind} plugin {name!r} is already installed by "
                f"{installed[0][0].distribution} ({installed[0][0].target}); "
                "register it under another name"
            )
        self._check(cls, name, f"{cls.__module__}:{cls.__qualname__}")
        self._memory[name] = cls
        return cls

    def unregister(self, name: str) -> None:
        """Remove an in-memory plugin."""
        self._memory.pop(name, None)
        self._loaded.pop(name, None)

    @contextmanager
    def registered(self, cls: type, name: str | None = None) -> Iterator[type]:
        """Register ``cls`` for the duration of a ``with`` block."""
        self.register(cls, name)
        try:
            yield cls
        finally:
            self.unregister(name or cls.name)  # type: ignore[attr-defined]

    def _base(self) -> type:
        base = _import_target(self._base_target)
        assert isinstance(base, type)
        return base

    def _check(self, cls: Any, name: str, target: str) -> None:
        problems = contract_problems(cls)
        if isinstance(cls, type):
            base = self._base()
            if not issubclass(cls, base):
                problems.insert(0, f"does not derive from {base.__module__}.{base.__qualname__}")
            elif getattr(cls, "name", None) not in (None, name):
                problems.append(f"declares name {cls.name!r} but is registered as {name!r}")
        if problems:
            raise PluginLoadError(
                f"{self.kind} plugin {name!r} ({target}) is broken: " + "; ".join(problems)
            )

    def _unknown(self, name: str) -> UnknownPluginError:
        names = self.names()
        installed = ", ".join(names) if names else "none"
        msg = f"unknown {self.kind} plugin {name!r}; installed: {installed}"
        close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
        if close:
            msg += f". Did you mean {close[0]!r}?"
        if not autoload_enabled():
            msg += f" (entry-point discovery is off: {AUTOLOAD_ENV} is set)"
        return UnknownPluginError(msg)

    def load(self, name: str) -> type[Plugin]:
        """Import and return the plugin class registered as ``name``.

        Raises
        ------
        UnknownPluginError
            No such name; the message lists the installed names and a close match.
        DuplicatePluginError
            Two distributions register the name.
        PluginLoadError
            Importing failed (the cause is chained; a ``sys.exit`` or ``KeyboardInterrupt``
            raised by the plugin's module counts as a failed import) or the class breaks the
            contract.
        """
        if name in self._memory:
            return self._memory[name]  # type: ignore[return-value]
        if name in self._loaded:
            return self._loaded[name]  # type: ignore[return-value]
        entries = self._entry_points().get(name)
        if not entries:
            raise self._unknown(name)
        if len(entries) > 1:
            who = " and ".join(f"{i.distribution} ({i.target})" for i, _ in entries)
            raise DuplicatePluginError(
                f"{self.kind} plugin {name!r} is registered by two distributions: {who}; "
                "uninstall one of them"
            )
        info, ep = entries[0]
        try:
            cls = ep.load()
        except (Exception, SystemExit, KeyboardInterrupt) as exc:
            raise PluginLoadError(
                f"{self.kind} plugin {name!r} ({info.target}, from {info.distribution}) "
                f"failed to import: {_import_failure(exc)}"
            ) from exc
        self._check(cls, name, info.target)
        self._loaded[name] = cls
        return cls

    def validate_params(
        self, name: str, params: Mapping[str, Any] | None = None, *, loc: str | None = None
    ) -> PluginConfig:
        """Validate ``params`` against the plugin's ``Config``.

        Errors name their location as ``<loc>.params.<field>`` (``loc`` defaults to the group's
        singular, e.g. ``aligner.params.sigma``).
        """
        cls = self.load(name)
        loc = loc or self.kind.removesuffix("s")
        try:
            return cls.Config.model_validate(dict(params or {}))
        except ValidationError as exc:
            what = f"invalid parameters for {self.kind} plugin {name!r}"
            raise PluginConfigError(
                validation_message(exc, what, cls.Config, prefix=f"{loc}.params")
            ) from exc

    def create(self, name: str, params: Mapping[str, Any] | None = None, **kwargs: Any) -> Any:
        """Load, validate ``params`` and build the plugin through ``from_config``."""
        config = self.validate_params(name, params)
        return self.load(name).from_config(config, **kwargs)

    def doctor(self) -> list[PluginStatus]:
        """Try to load every plugin of the group; report each outcome, never raise."""
        statuses: list[PluginStatus] = []
        for info in self.infos():
            try:
                self.load(info.name)
            except PluginError as exc:
                statuses.append(PluginStatus(info, False, str(exc)))
            else:
                statuses.append(PluginStatus(info, True))
        return statuses


REGISTRIES: dict[str, Registry] = {kind: Registry(kind) for kind in GROUPS}
"""One registry a group, by registry name."""

robots = REGISTRIES["robots"]
encoders = REGISTRIES["encoders"]
aligners = REGISTRIES["aligners"]
probes = REGISTRIES["probes"]
scalers = REGISTRIES["scalers"]
executors = REGISTRIES["executors"]
rows = REGISTRIES["rows"]
presets = REGISTRIES["presets"]
formats = REGISTRIES["formats"]


def registry(kind: str) -> Registry:
    """The registry of a group by name (``"robots"``, ``"encoders"``, ...)."""
    try:
        return REGISTRIES[kind]
    except KeyError:
        close = difflib.get_close_matches(kind, list(REGISTRIES), n=1)
        hint = f". Did you mean {close[0]!r}?" if close else ""
        raise UnknownPluginError(
            f"unknown plugin group {kind!r}; groups: {', '.join(REGISTRIES)}{hint}"
        ) from None
