"""``dadyn plugins doctor`` loads plugins in a child process: a plugin that hangs, calls
``os._exit`` or crashes at import is reported in its own row, and every other plugin is still
checked."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.plugin_check import check_plugins
from dadyn.registry import registry

runner = CliRunner()

HANGS = "import time\nwhile True:\n    time.sleep(0.05)\n"
EXITS = "import os\nos._exit(3)\n"
CRASHES = "import ctypes\nctypes.string_at(0)\n"


def _broken_line(name: str, module: str, why: str) -> str:
    return (
        f"broken: robots plugin {name!r} ({module}:Robot, from hostile-plugins) failed to "
        f"import: {why}"
    )


@pytest.mark.slow
def test_a_plugin_that_exits_or_crashes_fails_in_its_row_and_the_rest_are_checked(
    fake_dist,
) -> None:
    fake_dist(
        "hostile-plugins",
        {"dadyn.robots": {"aaexits": "doctor_exits:Robot", "aacrashes": "doctor_crashes:Robot"}},
        {"doctor_exits": EXITS, "doctor_crashes": CRASHES},
    )
    res = runner.invoke(app, ["plugins", "doctor"], env={"COLUMNS": "200"})
    assert res.exit_code == 1, res.output
    assert res.stderr.strip().splitlines() == [
        _broken_line("aacrashes", "doctor_crashes", "it killed the checking process with SIGSEGV"),
        _broken_line("aaexits", "doctor_exits", "it ended the checking process with exit code 3"),
    ]
    rows = [line for line in res.stdout.splitlines() if line.startswith("│")]
    names = [n for g in ("robots", "encoders", "aligners") for n in registry(g).names()]
    for name in names:
        (row,) = [r for r in rows if f"│ {name} " in r]
        assert ("broken" in row) == name.startswith("aa"), row


@pytest.mark.slow
def test_a_plugin_that_hangs_is_stopped_after_the_timeout(fake_dist) -> None:
    fake_dist("hostile-plugins", {"dadyn.robots": {"aahangs": "doctor_hangs:Robot"}},
              {"doctor_hangs": HANGS})  # fmt: skip
    statuses = check_plugins(["robots", "aligners"], timeout_s=15)
    by_name = {s.info.name: s for s in statuses}
    assert by_name["aahangs"].error == _broken_line(
        "aahangs", "doctor_hangs", "it did not finish within 15 s and was stopped"
    ).removeprefix("broken: ")
    assert [s.info.name for s in statuses] == ["aahangs", *registry("robots").names()[1:],
                                               *registry("aligners").names()]  # fmt: skip
    assert all(s.ok for s in statuses if s.info.name != "aahangs")


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_a_timeout_that_is_not_a_positive_number_is_refused(value: str) -> None:
    res = runner.invoke(app, ["plugins", "doctor", "--timeout", value])
    assert res.exit_code == 1
    assert res.stderr.startswith("error: --timeout must be a positive number of seconds, got ")
    assert len(res.stderr.strip().splitlines()) == 1
