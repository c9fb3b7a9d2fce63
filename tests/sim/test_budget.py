"""A simulated dataset past the memory budget, or of no finite size, is refused before it is
simulated, naming its size (issue 25 item 5)."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.sim.budget import (
    MAX_MINUTES,
    MAX_MINUTES_ENV,
    DatasetSizeError,
    check_dataset_minutes,
    dataset_bytes,
)
from dadyn.sim.plan import N_TEST, TEST_MINUTES, VAL_MINUTES

runner = CliRunner()


def test_the_size_counts_every_split() -> None:
    minutes = 20.0
    samples = (minutes + VAL_MINUTES + N_TEST * TEST_MINUTES) * 60 * 50
    assert dataset_bytes(minutes, 50.0) == pytest.approx(samples * 48 * 8)


@pytest.mark.parametrize(
    ("minutes", "message"),
    [
        (float("inf"), "--minutes must be a finite number of minutes, got inf"),
        (float("nan"), "--minutes must be a finite number of minutes, got nan"),
        (-1.0, "--minutes must be positive, got -1"),
    ],
)
def test_no_finite_size_is_refused(minutes: float, message: str) -> None:
    with pytest.raises(DatasetSizeError) as info:
        check_dataset_minutes(minutes, 50.0)
    assert str(info.value) == message


def test_past_the_budget_names_the_size_and_the_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(MAX_MINUTES_ENV, raising=False)
    check_dataset_minutes(MAX_MINUTES, 50.0)
    with pytest.raises(DatasetSizeError) as info:
        check_dataset_minutes(1e9, 50.0)
    tb = (1e9 + 15) * 60 * 50 * 48 * 8 / 1e12
    assert str(info.value).startswith(
        f"--minutes 1e+09: a dataset of 1e+09 min of training data at 50 Hz is about {tb:.3g} "
        f"TB in memory, more than the budget of {MAX_MINUTES:g} min (--max-minutes or "
        f"${MAX_MINUTES_ENV})"
    )
    check_dataset_minutes(1e9, 50.0, max_minutes=2e9)
    monkeypatch.setenv(MAX_MINUTES_ENV, "10")
    with pytest.raises(DatasetSizeError, match="more than the budget of 10 min"):
        check_dataset_minutes(20.0, 50.0)
    monkeypatch.setenv(MAX_MINUTES_ENV, "inf")
    with pytest.raises(DatasetSizeError, match=r"\$DADYN_MAX_MINUTES='inf' is not a positive"):
        check_dataset_minutes(20.0, 50.0)


@pytest.mark.parametrize("minutes", ["inf", "nan", "1e308", "1e9"])
def test_simulate_refuses_before_simulating(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, minutes: str
) -> None:
    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("simulated")

    monkeypatch.setattr("dadyn.sim.dataset.simulate_dataset", never)
    res = runner.invoke(app, ["simulate", "microcat", "--minutes", minutes, "--out", str(tmp_path)])
    assert res.exit_code == 1
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --minutes ")
    assert "Traceback" not in res.output
    res = runner.invoke(
        app,
        ["simulate", "microcat", "--minutes", "5", "--max-minutes", "1", "--out", str(tmp_path)],
    )
    assert res.exit_code == 1 and "more than the budget of 1 min" in res.stderr


def test_a_simulated_robot_checks_its_minutes_before_simulating(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from dadyn.registry import registry

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("simulated")

    monkeypatch.setattr("dadyn.sim.dataset.default_dataset", never)
    robot = registry("robots").create("microcat", {"minutes": 1e9})
    with pytest.raises(DatasetSizeError, match="robot 'microcat': minutes 1e"):
        robot.recordings()
