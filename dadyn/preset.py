"""Presets: named, complete experiment configurations, a plugin group (``dadyn.presets``).

``dadyn run --preset recommended`` starts from the preset's settings instead of the paper's
defaults; a config file, the flags and ``-o`` overrides then apply on top, in that order
(:func:`dadyn.config_file.experiment_config_data`). ``--print-config`` prints the resolved
result, which ``--config`` reads back. The built-in presets (``paper``, ``recommended``)
register through the same entry points as a third party's.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import Any, ClassVar

from dadyn.errors import DadynError
from dadyn.plugin import Plugin, PluginConfig

__all__ = ["Preset", "preset_settings"]


class Preset(Plugin):
    """A named configuration: ``summary`` says what it is for, :meth:`settings` what it sets."""

    summary: ClassVar[str] = ""

    def __init__(self, config: PluginConfig | None = None) -> None:
        self.config = self.Config() if config is None else config

    @abstractmethod
    def settings(self) -> dict[str, Any]:
        """The experiment settings the preset lays over the defaults, nested as in a config
        file (``{"scaler": {"name": "similarity", "params": {...}}, "train": {...}}``)."""


def preset_settings(name: str) -> dict[str, Any]:
    """The settings of the installed preset ``name``.

    Raises
    ------
    UnknownPluginError
        No preset of that name (the message lists the installed ones).
    DadynError
        The preset's settings are not a mapping of config keys.
    """
    from dadyn.registry import registry

    settings = registry("presets").create(name).settings()
    if not isinstance(settings, dict) or not all(isinstance(k, str) for k in settings):
        raise DadynError(
            f"preset {name!r}: settings() must return a mapping of config keys, got "
            f"{type(settings).__name__}; fix the preset plugin"
        )
    return settings
