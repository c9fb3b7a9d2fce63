"""Experiment configs from TOML, JSON or YAML files, with ``key=value`` overrides."""

from __future__ import annotations

import json
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from dadyn.errors import DadynError, validation_message

if TYPE_CHECKING:
    from dadyn.experiment import ExperimentConfig

M = TypeVar("M", bound=BaseModel)


class ConfigFileError(DadynError):
    """A config file or override that cannot be read or does not validate."""


def read_config_file(path: Path) -> dict[str, Any]:
    """Parse a ``.toml``, ``.json``, ``.yaml`` or ``.yml`` file into a mapping."""
    suffix = path.suffix.lower()
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigFileError(f"{path}: cannot read config file: {exc.strerror}") from exc
    try:
        if suffix == ".toml":
            data: Any = tomllib.loads(text)
        elif suffix == ".json":
            data = json.loads(text)
        elif suffix in (".yaml", ".yml"):
            data = yaml.safe_load(text) or {}
        else:
            raise ConfigFileError(
                f"{path}: unknown config format {suffix!r}; use .toml, .json, .yaml or .yml"
            )
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, yaml.YAMLError) as exc:
        raise ConfigFileError(f"{path}: not valid {suffix[1:].upper()}: {exc}") from exc
    if not isinstance(data, dict):
        raise ConfigFileError(f"{path}: the top level must be a table/mapping")
    return data


def deep_merge(base: dict[str, Any], update: dict[str, Any]) -> dict[str, Any]:
    """``update`` laid over ``base``, table by table (neither is modified)."""
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def parse_value(text: str) -> Any:
    """An override's value as YAML (``5`` an int, ``true`` a bool, ``[1, 2]`` a list); text
    that is not valid YAML stays the text."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


@dataclass(frozen=True)
class Override:
    """One ``key=value`` item: the dotted key's parts and the value parsed as YAML."""

    item: str
    key: tuple[str, ...]
    value: Any


def split_item(item: str, what: str = "override") -> tuple[tuple[str, ...], str]:
    """``key=value`` as the dotted key's parts and the value's text (not yet parsed).

    Raises
    ------
    ConfigFileError
        No ``=``, no key, or an empty part of the key (``train..epochs``), naming ``item``.
    """
    key, sep, value = item.partition("=")
    parts = tuple(part.strip() for part in key.split("."))
    if not sep:
        raise ConfigFileError(
            f"{what} {item!r} is not of the form key=value; give {item.strip() or 'key'}=<value>"
        )
    if not key.strip():
        raise ConfigFileError(
            f"{what} {item!r} is not of the form key=value; give the key before '=': <key>={value}"
        )
    if not all(parts):
        raise ConfigFileError(
            f"{what} {item!r}: the key {key.strip()!r} has an empty part; join its parts with "
            "single dots, e.g. train.epochs"
        )
    return parts, value


def parse_override(item: str) -> Override:
    """One ``-o key=value`` item (:func:`split_item`), its value parsed by :func:`parse_value`."""
    key, value = split_item(item)
    return Override(item=item, key=key, value=parse_value(value))


def set_key(data: dict[str, Any], key: Sequence[str], value: Any, item: str) -> None:
    """Set the dotted ``key`` of ``data`` in place, making the tables on the way.

    Raises
    ------
    ConfigFileError
        A part of the key on the way that holds a value, not a table, naming ``item``.
    """
    node = data
    for depth, part in enumerate(key[:-1], start=1):
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise ConfigFileError(
                f"override {item!r}: {'.'.join(key[:depth])} is {child!r}, not a table; set "
                f"{'.'.join(key[:depth])} itself or drop the value that replaces its table"
            )
        node = child
    node[key[-1]] = value


def apply_overrides(data: dict[str, Any], overrides: Sequence[str | Override]) -> dict[str, Any]:
    """``data`` (not modified) with dotted keys set: ``train.epochs=5``,
    ``aligner.params.sigma=0.5`` (values in YAML, :func:`parse_override`)."""
    out = json.loads(json.dumps(data))
    for item in overrides:
        parsed = parse_override(item) if isinstance(item, str) else item
        set_key(out, parsed.key, parsed.value, parsed.item)
    return out


@dataclass(frozen=True)
class Overrides:
    """The ``-o`` items of ``dadyn run``, ``compare`` and ``curve``: keys of the experiment
    config (``train.batch_size=128``), and plugin parameters addressed by the plugin's group
    and name (``aligners.mmd.sigma=0.5``: the parameter of every component that is that
    plugin), in the order given (:func:`parse_overrides`)."""

    config: tuple[Override, ...] = ()
    plugins: tuple[Override, ...] = ()

    def params(self, group: str) -> dict[str, dict[str, Any]]:
        """The parameters given for each plugin of ``group``, by plugin name."""
        out: dict[str, dict[str, Any]] = {}
        for o in self.plugins:
            if o.key[0] == group:
                set_key(out.setdefault(o.key[1], {}), o.key[2:], o.value, o.item)
        return out

    def without(self, *groups: str) -> Overrides:
        """These overrides less the plugin parameters of ``groups`` (which a command lays
        over each cell itself)."""
        return Overrides(self.config, tuple(o for o in self.plugins if o.key[0] not in groups))


def parse_overrides(items: Sequence[str]) -> Overrides:
    """The experiment commands' ``-o`` items: a key whose first part is a plugin group of the
    config's components (:data:`~dadyn.experiment.config.COMPONENT_GROUPS`: robots, encoders,
    aligners, probes, scalers) is ``<group>.<name>.<parameter>``; any other is a config key,
    checked when the config is validated (with a close match for a misspelt one).

    Raises
    ------
    ConfigFileError
        An item that is not ``key=value`` (:func:`split_item`), or a group's key without a
        plugin name and parameter, naming the item and the form to use.
    """
    from dadyn.experiment.config import COMPONENT_GROUPS

    groups = set(COMPONENT_GROUPS.values())
    config: list[Override] = []
    plugins: list[Override] = []
    for item in items:
        parsed = parse_override(item)
        if parsed.key[0] not in groups:
            config.append(parsed)
        elif len(parsed.key) < 3:
            group = parsed.key[0]
            raise ConfigFileError(
                f"override {item!r}: give the plugin and its parameter, "
                f"{group}.<name>.<parameter>=<value>"
            )
        else:
            plugins.append(parsed)
    return Overrides(tuple(config), tuple(plugins))


def _apply_plugin_params(data: dict[str, Any], overrides: Sequence[Override]) -> None:
    """Set each ``<group>.<name>.<parameter>`` override on every component of ``data`` that
    is that plugin; one that no component is is refused."""
    from dadyn.experiment.config import COMPONENT_GROUPS

    for o in overrides:
        group, name, param = o.key[0], o.key[1], o.key[2:]
        keys = [k for k, g in COMPONENT_GROUPS.items() if g == group]
        comps = [data.get(k) for k in keys]
        if group == "robots" and isinstance(data.get("extra_sources"), list):
            comps += data["extra_sources"]
        using = [c for c in comps if isinstance(c, dict) and c.get("name") == name]
        if not using:
            names = ", ".join(f"{k}: {data.get(k, {}).get('name')}" for k in keys)
            raise ConfigFileError(
                f"override {o.item!r}: no component of the config is the {group} plugin "
                f"{name!r} ({names}); name that plugin first (-o {keys[0]}.name={name}) or "
                f"set {keys[0]}.params.{'.'.join(param)} instead"
            )
        for comp in using:
            set_key(comp.setdefault("params", {}), param, o.value, o.item)


def build_model(model: type[M], data: dict[str, Any], what: str) -> M:
    """Validate ``data`` as ``model`` with located, readable errors."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ConfigFileError(validation_message(exc, what, model)) from exc


def experiment_config_data(
    file: Path | None,
    flags: Mapping[str, object],
    overrides: Overrides | Sequence[str] = (),
    *,
    cache_dir: Path | None = None,
    preset: str | None = None,
) -> dict[str, Any]:
    """An experiment config as a mapping, not yet validated: the defaults (the paper's, or
    those of the ``preset``, :mod:`dadyn.preset`), laid over by the config ``file``, then the
    command's ``flags``, then the ``-o key=value`` overrides (:func:`parse_overrides`): the
    config keys, then the plugin parameters on the components that are those plugins.

    ``flags`` maps dotted keys (``"train.epochs"``) to the flag's value, ``None`` for a flag
    that was not given. ``dadyn run`` validates the mapping (:func:`experiment_config`);
    ``dadyn compare`` lays each cell's aligner, encoder and seed over it. ``cache_dir``
    (``--cache-dir``) becomes the ``cache_dir`` parameter of each robot plugin whose config
    has one (the simulated robots) and that the config does not set itself.
    """
    from dadyn.experiment import ExperimentConfig

    parsed = overrides if isinstance(overrides, Overrides) else parse_overrides(overrides)
    given = read_config_file(file) if file else {}
    for key, value in flags.items():
        if value is not None:
            set_key(given, key.split("."), value, f"{key}={value}")
    given = apply_overrides(given, parsed.config)
    defaults = ExperimentConfig().model_dump(mode="json")
    if preset is not None:
        from dadyn.preset import preset_settings

        defaults = _laid_over(defaults, preset_settings(preset))
    data = _laid_over(defaults, given)
    _apply_plugin_params(data, parsed.plugins)
    if cache_dir is not None:
        _set_cache_dir(data, cache_dir)
    return data


def _set_cache_dir(data: dict[str, Any], cache_dir: Path) -> None:
    from dadyn.registry import registry

    robots = registry("robots")
    extras = data.get("extra_sources")
    extras = extras if isinstance(extras, list) else []
    for comp in [data.get("source"), data.get("target"), *extras]:
        twin = isinstance(comp, dict) and str(comp.get("name", "")).startswith("twin:")
        if not isinstance(comp, dict) or (comp.get("name") not in robots.names() and not twin):
            continue
        params = comp.setdefault("params", {})
        if twin or "cache_dir" in robots.load(comp["name"]).Config.model_fields:
            params.setdefault("cache_dir", str(cache_dir))


def _laid_over(defaults: dict[str, Any], given: dict[str, Any]) -> dict[str, Any]:
    """``given`` merged over ``defaults``; a component renamed without params starts from
    the new plugin's own defaults."""
    data = deep_merge(defaults, given)
    for key in _renamed_without_params(defaults, given):
        data[key] = {**data[key], "params": {}}
    return data


def _renamed_without_params(defaults: dict[str, Any], given: dict[str, Any]) -> list[str]:
    """The components ``given`` names differently from the defaults without giving params:
    another plugin starts from its own defaults, not from the default plugin's parameters
    (``--baseline-encoder gru`` over ``cnn``'s ``dense``)."""
    return [
        key
        for key, comp in given.items()
        if isinstance(comp, dict)
        and isinstance(defaults.get(key), dict)
        and "params" in defaults[key]
        and "params" not in comp
        and comp.get("name", defaults[key].get("name")) != defaults[key].get("name")
    ]


def experiment_config(
    file: Path | None,
    flags: Mapping[str, object],
    overrides: Overrides | Sequence[str] = (),
    *,
    cache_dir: Path | None = None,
    preset: str | None = None,
) -> ExperimentConfig:
    """The experiment config of :func:`experiment_config_data`, validated and resolved once
    (:func:`dadyn.experiment.resolve_config`: every plugin's parameters checked, defaults in).

    Raises
    ------
    ConfigFileError
        A file or override that cannot be read, or a config that does not validate.
    PluginError
        An unknown plugin or preset, or parameters its ``Config`` refuses.
    """
    from dadyn.experiment import ExperimentConfig, resolve_config

    data = experiment_config_data(file, flags, overrides, cache_dir=cache_dir, preset=preset)
    return resolve_config(build_model(ExperimentConfig, data, "invalid experiment config"))
