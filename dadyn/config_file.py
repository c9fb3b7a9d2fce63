"""Experiment configs from TOML, JSON or YAML files, with ``key=value`` overrides."""

from __future__ import annotations

import json
import tomllib
from collections.abc import Mapping, Sequence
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


def _parse_value(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Set dotted keys: ``train.epochs=5``, ``aligner.params.sigma=0.5`` (values in YAML)."""
    out = json.loads(json.dumps(data))
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigFileError(f"override {item!r} is not of the form key=value")
        parts = key.strip().split(".")
        node = out
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ConfigFileError(
                    f"override {item!r}: {'.'.join(parts[: parts.index(part) + 1])} is not a table"
                )
            node = child
        node[parts[-1]] = _parse_value(value)
    return out


def build_model(model: type[M], data: dict[str, Any], what: str) -> M:
    """Validate ``data`` as ``model`` with located, readable errors."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ConfigFileError(validation_message(exc, what, model)) from exc


def experiment_config_data(
    file: Path | None,
    flags: Mapping[str, object],
    overrides: Sequence[str] = (),
    *,
    cache_dir: Path | None = None,
    preset: str | None = None,
) -> dict[str, Any]:
    """An experiment config as a mapping, not yet validated: the defaults (the paper's, or
    those of the ``preset``, :mod:`dadyn.preset`), laid over by the config ``file``, then the
    command's ``flags``, then the ``-o key=value`` overrides.

    ``flags`` maps dotted keys (``"train.epochs"``) to the flag's value, ``None`` for a flag
    that was not given. ``dadyn run`` validates the mapping (:func:`experiment_config`);
    ``dadyn compare`` lays each cell's aligner, encoder and seed over it. ``cache_dir``
    (``--cache-dir``) becomes the ``cache_dir`` parameter of each robot plugin whose config
    has one (the simulated robots) and that the config does not set itself.
    """
    from dadyn.experiment import ExperimentConfig

    given = apply_overrides(read_config_file(file) if file else {}, _flag_items(flags))
    given = apply_overrides(given, list(overrides))
    defaults = ExperimentConfig().model_dump(mode="json")
    if preset is not None:
        from dadyn.preset import preset_settings

        defaults = _laid_over(defaults, preset_settings(preset))
    data = _laid_over(defaults, given)
    if cache_dir is not None:
        _set_cache_dir(data, cache_dir)
    return data


def _set_cache_dir(data: dict[str, Any], cache_dir: Path) -> None:
    from dadyn.registry import registry

    robots = registry("robots")
    for key in ("source", "target"):
        comp = data.get(key)
        twin = isinstance(comp, dict) and str(comp.get("name", "")).startswith("twin:")
        if not isinstance(comp, dict) or (comp.get("name") not in robots.names() and not twin):
            continue
        params = comp.setdefault("params", {})
        if twin or "cache_dir" in robots.load(comp["name"]).Config.model_fields:
            params.setdefault("cache_dir", str(cache_dir))


def _flag_items(flags: Mapping[str, object]) -> list[str]:
    return [f"{k}={v}" for k, v in flags.items() if v is not None]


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
    overrides: Sequence[str] = (),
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
