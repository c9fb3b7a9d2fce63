"""The preset check."""

from __future__ import annotations

from dadyn.plugin import PluginConfig
from dadyn.testing.contract import (
    _build,
    _fail,
    check_config,
    check_contract,
)


def check_preset(cls: type, config: PluginConfig | None = None) -> None:
    """Check a preset class against the preset contract; raise AssertionError if broken.

    Built by ``from_config(config)``, ``summary`` must be a non-empty string and
    ``settings()`` a mapping that, laid over the defaults, validates and resolves as an
    experiment config (every plugin it names installed, their parameters valid); the same
    settings on a second call.
    """
    from dadyn.config_file import build_model, deep_merge
    from dadyn.experiment import ExperimentConfig, resolve_config
    from dadyn.preset import Preset
    from dadyn.registry import PluginError

    check_contract(cls, Preset)
    cfg = check_config(cls, config)
    if not isinstance(getattr(cls, "summary", None), str) or not cls.summary.strip():
        raise _fail(cls, "summary must say in a few words what the preset is for")
    settings = _build(cls, cfg, 0, {}).settings()
    if not isinstance(settings, dict):
        raise _fail(cls, f"settings() must return a dict, got {type(settings).__name__}")
    data = deep_merge(ExperimentConfig().model_dump(mode="json"), settings)
    try:
        resolve_config(build_model(ExperimentConfig, data, f"preset {cls.name!r}"))
    except (ValueError, PluginError) as exc:
        raise _fail(cls, f"settings() do not make a valid experiment config: {exc}") from None
    if _build(cls, cfg, 0, {}).settings() != settings:
        raise _fail(cls, "settings() gave different settings on a second call")
