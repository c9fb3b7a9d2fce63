"""The calibration script's command line: robots come from the registry, by name."""

from __future__ import annotations

import pytest

from dadyn.sim.calibrate import main


def test_an_unknown_robot_is_named_with_the_installed_ones(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["ucat", "nocat"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "unknown robots plugin 'nocat'" in err
    assert "installed: " in err and "ucat" in err


def test_two_robots_are_required(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["ucat"])
    assert "the following arguments are required: target" in capsys.readouterr().err
