"""The entry-point registries: discovery, lazy loading and every error path."""

from __future__ import annotations

import re
import sys

import pytest

from dadyn import registry as reg
from dadyn.registry import (
    DuplicatePluginError,
    PluginConfigError,
    PluginLoadError,
    UnknownPluginError,
)

GOOD_ROBOT = """
from pathlib import Path
from dadyn.plugin import PluginConfig
from dadyn.robot import Robot

class Cfg(PluginConfig):
    speed: float = 1.0

class Tiny(Robot):
    name = "tiny"
    Config = Cfg
    def __init__(self, config=None):
        self.config = config
    def descriptor(self):
        raise NotImplementedError
    def recordings(self):
        return []
"""


def test_builtin_robots_are_listed_from_entry_points() -> None:
    infos = {i.name: i for i in reg.robots.infos()}
    assert {"ucat", "microcat"} <= set(infos)
    assert infos["ucat"].target == "dadyn_ucat:UCat"
    assert infos["ucat"].distribution == "dadyn"
    assert infos["ucat"].source == "entry-point"


def test_listing_imports_nothing(fake_dist) -> None:
    fake_dist("lazy-plugin", {"dadyn.robots": {"lazy": "lazy_mod:Lazy"}}, {"lazy_mod": "x = 1"})
    assert "lazy" in reg.robots.names()
    assert "lazy_mod" not in sys.modules


def test_load_returns_the_class_and_create_builds_it(fake_dist) -> None:
    fake_dist("tiny-robot", {"dadyn.robots": {"tiny": "tiny_mod:Tiny"}}, {"tiny_mod": GOOD_ROBOT})
    cls = reg.robots.load("tiny")
    assert cls.__name__ == "Tiny"
    robot = reg.robots.create("tiny", {"speed": 2.5})
    assert robot.config.speed == 2.5


def test_unknown_name_lists_installed_and_suggests() -> None:
    with pytest.raises(UnknownPluginError) as err:
        reg.robots.load("ucta")
    assert str(err.value) == (
        "unknown robots plugin 'ucta'; installed: microcat, ucat. Did you mean 'ucat'?"
    )


def test_unknown_name_without_close_match() -> None:
    with pytest.raises(UnknownPluginError) as err:
        reg.robots.load("zzzzzz")
    assert str(err.value) == "unknown robots plugin 'zzzzzz'; installed: microcat, ucat"


def test_same_name_from_two_distributions_names_both(fake_dist) -> None:
    fake_dist("dist-one", {"dadyn.robots": {"twin": "twin_a:Tiny"}}, {"twin_a": GOOD_ROBOT})
    fake_dist("dist-two", {"dadyn.robots": {"twin": "twin_b:Tiny"}}, {"twin_b": GOOD_ROBOT})
    with pytest.raises(DuplicatePluginError) as err:
        reg.robots.load("twin")
    msg = str(err.value)
    assert msg.startswith("robots plugin 'twin' is registered by two distributions: ")
    assert "dist-one (twin_a:Tiny)" in msg
    assert "dist-two (twin_b:Tiny)" in msg
    assert [i.distribution for i in reg.robots.infos() if i.name == "twin"] == [
        "dist-one",
        "dist-two",
    ]


def test_import_error_is_chained_and_breaks_nothing_else(fake_dist) -> None:
    fake_dist(
        "broken-plugin",
        {"dadyn.robots": {"broken": "broken_mod:Broken"}},
        {"broken_mod": "import not_a_module_anywhere\n"},
    )
    with pytest.raises(PluginLoadError) as err:
        reg.robots.load("broken")
    assert str(err.value) == (
        "robots plugin 'broken' (broken_mod:Broken, from broken-plugin) failed to import: "
        "ModuleNotFoundError: No module named 'not_a_module_anywhere'"
    )
    assert isinstance(err.value.__cause__, ModuleNotFoundError)
    assert reg.robots.load("ucat").name == "ucat"


def test_wrong_base_class_is_reported(fake_dist) -> None:
    fake_dist(
        "wrong-base",
        {"dadyn.robots": {"notrobot": "wrong_mod:NotRobot"}},
        {"wrong_mod": "class NotRobot:\n    name = 'notrobot'\n"},
    )
    with pytest.raises(PluginLoadError) as err:
        reg.robots.load("notrobot")
    assert str(err.value).startswith(
        "robots plugin 'notrobot' (wrong_mod:NotRobot) is broken: "
        "does not derive from dadyn.robot.Robot; has no pydantic 'Config' class"
    )


def test_contract_checks_config_frozen_and_forbid(fake_dist) -> None:
    src = GOOD_ROBOT.replace(
        "class Cfg(PluginConfig):",
        "from pydantic import BaseModel\nclass Cfg(BaseModel):",
    )
    fake_dist("loose", {"dadyn.robots": {"tiny": "loose_mod:Tiny"}}, {"loose_mod": src})
    with pytest.raises(PluginLoadError) as err:
        reg.robots.load("tiny")
    assert str(err.value) == (
        "robots plugin 'tiny' (loose_mod:Tiny) is broken: Cfg is not frozen "
        "(model_config frozen=True); Cfg does not forbid extra keys (extra='forbid')"
    )


def test_name_mismatch_is_reported(fake_dist) -> None:
    fake_dist("renamed", {"dadyn.robots": {"other": "ren_mod:Tiny"}}, {"ren_mod": GOOD_ROBOT})
    with pytest.raises(PluginLoadError, match=re.escape("declares name 'tiny' but is registered")):
        reg.robots.load("other")


def test_doctor_reports_each_plugin(fake_dist) -> None:
    fake_dist(
        "broken-plugin",
        {"dadyn.robots": {"broken": "broken_mod2:Broken"}},
        {"broken_mod2": "raise RuntimeError('boom')\n"},
    )
    statuses = {s.info.name: s for s in reg.robots.doctor()}
    assert statuses["ucat"].ok and statuses["microcat"].ok
    assert not statuses["broken"].ok
    assert statuses["broken"].error.endswith("failed to import: RuntimeError: boom")


def test_disable_autoload_switches_discovery_off(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DADYN_DISABLE_PLUGIN_AUTOLOAD", "1")
    assert reg.robots.names() == []
    with pytest.raises(UnknownPluginError) as err:
        reg.robots.load("ucat")
    assert str(err.value) == (
        "unknown robots plugin 'ucat'; installed: none "
        "(entry-point discovery is off: DADYN_DISABLE_PLUGIN_AUTOLOAD is set)"
    )


def test_in_memory_register(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DADYN_DISABLE_PLUGIN_AUTOLOAD", "1")
    ns: dict = {}
    exec(GOOD_ROBOT, ns)
    with reg.robots.registered(ns["Tiny"]):
        assert reg.robots.names() == ["tiny"]
        assert reg.robots.infos()[0].source == "memory"
        assert reg.robots.load("tiny") is ns["Tiny"]
        with pytest.raises(DuplicatePluginError, match="already registered in memory"):
            reg.robots.register(ns["Tiny"])
    assert reg.robots.names() == []


def test_register_refuses_an_installed_name() -> None:
    ns: dict = {}
    exec(GOOD_ROBOT.replace('name = "tiny"', 'name = "ucat"'), ns)
    with pytest.raises(DuplicatePluginError) as err:
        reg.robots.register(ns["Tiny"])
    assert str(err.value) == (
        "robots plugin 'ucat' is already installed by dadyn (dadyn_ucat:UCat); "
        "register it under another name"
    )


def test_register_checks_the_contract() -> None:
    class NoConfig:
        name = "noconfig"

    with pytest.raises(PluginLoadError, match=re.escape("does not derive from dadyn.robot.Robot")):
        reg.robots.register(NoConfig)


def test_params_errors_carry_their_location() -> None:
    with pytest.raises(PluginConfigError) as err:
        reg.robots.validate_params("ucat", {"minutes": -1, "colour": "red"})
    assert str(err.value) == (
        "invalid parameters for robots plugin 'ucat':\n"
        "  robot.params.minutes: Input should be greater than 0 (got -1)\n"
        "  robot.params.colour: Extra inputs are not permitted (got 'red')"
    )


def test_unknown_group() -> None:
    with pytest.raises(UnknownPluginError) as err:
        reg.registry("robot")
    assert str(err.value) == (
        "unknown plugin group 'robot'; groups: robots, encoders, aligners, probes, scalers, "
        "executors, rows, presets, formats. "
        "Did you mean 'robots'?"
    )


@pytest.mark.parametrize(
    ("source", "reason"),
    [
        ("import sys\nsys.exit(3)\n", "it called sys.exit(3) at import"),
        ("raise KeyboardInterrupt\n", "it raised KeyboardInterrupt at import"),
    ],
)
def test_exit_or_interrupt_at_import_is_a_broken_plugin(fake_dist, source, reason) -> None:
    fake_dist("exiting-plugin", {"dadyn.robots": {"quits": "quits_mod:Q"}}, {"quits_mod": source})
    with pytest.raises(PluginLoadError) as err:
        reg.robots.load("quits")
    assert str(err.value) == (
        f"robots plugin 'quits' (quits_mod:Q, from exiting-plugin) failed to import: {reason}"
    )
    statuses = {s.info.name: s for s in reg.robots.doctor()}
    assert statuses["ucat"].ok and not statuses["quits"].ok
