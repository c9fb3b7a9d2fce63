"""The robot check."""

from __future__ import annotations

from typing import Any

from dadyn.plugin import PluginConfig
from dadyn.robot import Robot, RobotDescriptor
from dadyn.testing.contract import (
    _build,
    _fail,
    check_config,
    check_contract,
)


def check_robot(cls: type, config: PluginConfig | None = None, **kwargs: Any) -> None:
    """Check a robot class against the robot contract; raise AssertionError if broken.

    Built by ``from_config(config)``, ``descriptor()`` must return a
    :class:`~dadyn.robot.RobotDescriptor` (the same one on each call) and ``recordings`` must
    be callable. Nothing is simulated or read: the recordings are checked where they are
    loaded, against the descriptor.
    """
    check_contract(cls, Robot)
    cfg = check_config(cls, config)
    robot = _build(cls, cfg, 0, kwargs)
    if not isinstance(robot, Robot):
        raise _fail(cls, f"from_config built a {type(robot).__name__}, not a Robot")
    try:
        desc = robot.descriptor()
    except Exception as exc:
        raise _fail(cls, f"descriptor() failed: {type(exc).__name__}: {exc}") from exc
    if not isinstance(desc, RobotDescriptor):
        raise _fail(
            cls, f"descriptor() returned a {type(desc).__name__}, not a dadyn.robot.RobotDescriptor"
        )
    if robot.descriptor() != desc:
        raise _fail(cls, "descriptor() returned a different descriptor on a second call")
    if not callable(robot.recordings):
        raise _fail(cls, "recordings is not callable")
