"""The plugin contract helper."""

from __future__ import annotations

import re

import pytest
from pydantic import BaseModel

from dadyn.plugin import Plugin, PluginConfig, contract_problems


class Good(Plugin):
    name = "good"

    class Config(PluginConfig):
        k: int = 1

    def __init__(self, config: Config) -> None:
        self.config = config


def test_good_plugin_has_no_problems() -> None:
    assert contract_problems(Good) == []


def test_from_config_defaults_and_type_check() -> None:
    assert Good.from_config().config.k == 1
    assert Good.from_config(Good.Config(k=3)).config.k == 3
    with pytest.raises(TypeError, match=re.escape("Good.from_config expects a Config, got dict")):
        Good.from_config({"k": 3})  # type: ignore[arg-type]


def test_problems_listed() -> None:
    class Loose(BaseModel):
        pass

    class Bad:
        Config = Loose

    assert contract_problems(Bad) == [
        "has no string attribute 'name'",
        "Loose is not frozen (model_config frozen=True)",
        "Loose does not forbid extra keys (extra='forbid')",
        "has no classmethod 'from_config'",
    ]
    assert contract_problems(42) == ["is a int, not a class"]
