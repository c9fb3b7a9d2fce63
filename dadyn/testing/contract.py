"""The contract every plugin meets, and the helpers every group's check uses."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
from pydantic import ValidationError
from torch import nn

from dadyn.plugin import PluginConfig, contract_problems


def _who(cls: type) -> str:
    name = getattr(cls, "name", None)
    return f"{cls.__name__} ({name!r})" if isinstance(name, str) else cls.__name__


def _fail(cls: type, message: str) -> AssertionError:
    return AssertionError(f"{_who(cls)}: {message}")


def check_contract(cls: type, interface: type) -> None:
    """The registry's contract (:func:`dadyn.plugin.contract_problems`) and the interface."""
    problems = contract_problems(cls)
    if isinstance(cls, type) and not issubclass(cls, interface):
        problems.insert(0, f"does not derive from {interface.__module__}.{interface.__qualname__}")
    if problems:
        raise _fail(cls, "breaks the plugin contract: " + "; ".join(problems))


def check_config(cls: type, config: PluginConfig | None = None) -> PluginConfig:
    """``Config`` round-trips through ``model_dump`` (Python and JSON), is frozen and forbids
    unknown keys. Returns the config checked (the defaults when ``config`` is None)."""
    config_cls = cls.Config
    try:
        cfg = config if config is not None else config_cls()
    except ValidationError as exc:
        raise _fail(cls, f"{config_cls.__name__}() has no valid defaults: {exc}") from exc
    if not isinstance(cfg, config_cls):
        raise _fail(cls, f"config is a {type(cfg).__name__}, not a {config_cls.__name__}")
    for mode in ("python", "json"):
        dumped = cfg.model_dump(mode=mode)
        try:
            again = config_cls.model_validate(dumped)
        except ValidationError as exc:
            raise _fail(
                cls,
                f"{config_cls.__name__}.model_dump(mode={mode!r}) does not validate back: {exc}",
            ) from exc
        if again != cfg:
            raise _fail(
                cls,
                f"{config_cls.__name__} does not round-trip through model_dump(mode={mode!r}): "
                f"{cfg!r} became {again!r}",
            )
    field = next(iter(config_cls.model_fields), "probe")
    try:
        setattr(cfg, field, getattr(cfg, field, None))
    except ValidationError as exc:
        if not any(e["type"] == "frozen_instance" for e in exc.errors()):
            raise _fail(cls, f"{config_cls.__name__} is not frozen: {exc}") from exc
    except (AttributeError, TypeError, ValueError) as exc:
        raise _fail(cls, f"{config_cls.__name__} is not frozen: {exc}") from exc
    else:
        raise _fail(cls, f"{config_cls.__name__} is not frozen: assigning {field!r} succeeded")
    try:
        config_cls.model_validate({**cfg.model_dump(), "__not_a_field__": 1})
    except ValidationError:
        pass
    else:
        raise _fail(cls, f"{config_cls.__name__} accepts an unknown key (set extra='forbid')")
    return cfg


def _build(cls: type, cfg: PluginConfig, seed: int, kwargs: Mapping[str, Any]) -> Any:
    torch.manual_seed(seed)
    try:
        return cls.from_config(cfg, **kwargs)
    except Exception as exc:
        raise _fail(
            cls,
            f"from_config(config, {', '.join(f'{k}=…' for k in kwargs)}) failed: "
            f"{type(exc).__name__}: {exc}",
        ) from exc


def _check_rebuilds(
    cls: type, cfg: PluginConfig, seed: int, kwargs: Mapping[str, Any], module: nn.Module
) -> tuple[nn.Module, nn.Module]:
    """A second build under ``seed`` has ``module``'s weights, and a build under another seed
    loads them. Returns (the second build, the reloaded one)."""
    other = _build(cls, cfg, seed, kwargs)
    for key, value in module.state_dict().items():
        if not torch.equal(value, other.state_dict()[key]):
            raise _fail(cls, f"is not deterministic under a seed: {key!r} differs between builds")
    restored = _build(cls, cfg, seed + 1, kwargs)
    try:
        restored.load_state_dict(module.state_dict())
    except Exception as exc:
        raise _fail(cls, f"cannot load its own state_dict: {exc}") from exc
    return other, restored


def _scalar(cls: type, value: object, what: str) -> torch.Tensor:
    if not isinstance(value, torch.Tensor):
        raise _fail(cls, f"{what} returned a {type(value).__name__}, not a torch.Tensor")
    if value.ndim != 0:
        raise _fail(cls, f"{what} returned shape {tuple(value.shape)}, not a scalar (shape ())")
    if not value.is_floating_point():
        raise _fail(cls, f"{what} returned dtype {value.dtype}, not a floating-point scalar")
    if not torch.isfinite(value):
        raise _fail(cls, f"{what} returned {value.item()}, not a finite number")
    return value


def _check_stats(cls: type, stats: object, after: str) -> None:
    """``stats`` is a dict of names to plain numbers (what the trainer and reports log)."""
    if not isinstance(stats, dict):
        raise _fail(cls, f"stats after {after} is a {type(stats).__name__}, not a dict")
    bad = {
        k: v
        for k, v in stats.items()
        if not isinstance(k, str) or isinstance(v, bool) or not isinstance(v, int | float)
    }
    if bad:
        raise _fail(
            cls,
            f"stats after {after} must map names to floats (use .item()), got {bad!r}",
        )


def _trainable(module: nn.Module) -> list[nn.Parameter]:
    return [p for p in module.parameters() if p.requires_grad]
