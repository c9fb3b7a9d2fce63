"""The contract every plugin class meets: a ``name``, a frozen pydantic ``Config`` and
``from_config``.

Plugins of every group (robots, encoders, aligners, probes) derive from :class:`Plugin`
through their group's interface, so the registry can validate parameters before it builds
anything and the experiment config can report errors like ``aligner.params.sigma``.
"""

from __future__ import annotations

from abc import ABCMeta
from typing import Any, ClassVar, Self

from pydantic import BaseModel, ConfigDict

CONFIG_RULES = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)
"""The one rule of every config model (plugins' ``Config``, the experiment, training, windows,
robot descriptors, simulator settings): immutable, unknown keys are errors, and every float is
finite (``inf`` and ``nan`` are refused like any other bad value, located by key path)."""


class PluginConfig(BaseModel):
    """Base of every plugin's ``Config``: :data:`CONFIG_RULES`."""

    model_config = CONFIG_RULES


class Plugin(metaclass=ABCMeta):
    """Mixin for plugin classes.

    Attributes
    ----------
    name
        The name the plugin is registered under (its entry-point name).
    Config
        A :class:`PluginConfig` subclass validating the plugin's parameters.
    """

    name: ClassVar[str]
    Config: ClassVar[type[PluginConfig]] = PluginConfig

    @classmethod
    def from_config(cls, config: PluginConfig | None = None, **kwargs: Any) -> Self:
        """Build the plugin from a validated config (defaults when ``None``).

        Subclasses whose constructor needs more than the config (e.g. input sizes known only
        once the data are built) take those as keyword arguments.
        """
        config = cls.Config() if config is None else config
        if not isinstance(config, cls.Config):
            raise TypeError(
                f"{cls.__name__}.from_config expects a {cls.Config.__name__}, "
                f"got {type(config).__name__}"
            )
        return cls(config, **kwargs)  # type: ignore[call-arg]


def contract_problems(cls: object) -> list[str]:
    """List the ways ``cls`` breaks the plugin contract (empty when it meets it)."""
    if not isinstance(cls, type):
        return [f"is a {type(cls).__name__}, not a class"]
    problems: list[str] = []
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name:
        problems.append("has no string attribute 'name'")
    config = getattr(cls, "Config", None)
    if not (isinstance(config, type) and issubclass(config, BaseModel)):
        problems.append("has no pydantic 'Config' class")
    else:
        if not config.model_config.get("frozen", False):
            problems.append(f"{config.__name__} is not frozen (model_config frozen=True)")
        if config.model_config.get("extra") != "forbid":
            problems.append(f"{config.__name__} does not forbid extra keys (extra='forbid')")
    if not callable(getattr(cls, "from_config", None)):
        problems.append("has no classmethod 'from_config'")
    abstract = sorted(getattr(cls, "__abstractmethods__", ()))
    if abstract:
        problems.append(f"leaves abstract methods unimplemented: {', '.join(abstract)}")
    return problems
