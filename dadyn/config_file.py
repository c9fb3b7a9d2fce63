"""Experiment configs from TOML, JSON or YAML files, with ``key=value`` overrides."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

M = TypeVar("M", bound=BaseModel)


class ConfigFileError(ValueError):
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


def validation_message(exc: ValidationError, what: str) -> str:
    """A pydantic error as ``what`` followed by one ``location: message`` line per problem."""
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"]) or "(top level)"
        got = f" (got {err['input']!r})" if err["type"] not in ("missing",) else ""
        lines.append(f"{loc}: {err['msg']}{got}")
    return f"{what}:\n  " + "\n  ".join(lines)


def build_model(model: type[M], data: dict[str, Any], what: str) -> M:
    """Validate ``data`` as ``model`` with located, readable errors."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ConfigFileError(validation_message(exc, what)) from exc
