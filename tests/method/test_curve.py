"""The label-efficiency curve: its summary, its break-even, and ``dadyn curve`` end to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.errors import DadynError
from dadyn.experiment import SOURCE_ONLY, TARGET_ONLY, ExperimentConfig
from dadyn.experiment.curve import (
    CURVE_COLUMNS,
    METRICS,
    break_even,
    curve_summary,
    plan_curve,
    write_curve,
)
from tests.method.toy import toy_cli_args

runner = CliRunner()


def _curve(values: dict[tuple[str, float], list[float]]) -> pd.DataFrame:
    """A curve frame whose every metric is the given RMSE vx, per model × minutes × seed."""
    rows = [
        {"model": m, "minutes": mins, "seed": k, **dict.fromkeys(METRICS, v)}
        for (m, mins), vs in values.items()
        for k, v in enumerate(vs)
    ]
    return pd.DataFrame(rows)[list(CURVE_COLUMNS)]


def test_the_summary_is_mean_and_std_over_seeds() -> None:
    curve = _curve({(TARGET_ONLY, 1.0): [0.1, 0.2, 0.4], (SOURCE_ONLY, 1.0): [0.3, 0.3, 0.3]})
    summary = curve_summary(curve)
    assert list(summary["model"]) == [TARGET_ONLY, SOURCE_ONLY]
    first = summary.iloc[0]
    assert first["rmse_vx_mean"] == pytest.approx(np.mean([0.1, 0.2, 0.4]))
    assert first["mae_wz_std"] == pytest.approx(np.std([0.1, 0.2, 0.4], ddof=1))


def test_break_even_is_the_fewest_minutes_within_five_percent() -> None:
    curve = _curve(
        {
            (TARGET_ONLY, 1.0): [0.10],
            (SOURCE_ONLY, 1.0): [0.06],
            (TARGET_ONLY, 2.0): [0.064],
            (SOURCE_ONLY, 2.0): [0.06],
            (TARGET_ONLY, 5.0): [0.062],
            (SOURCE_ONLY, 5.0): [0.06],
        }
    )
    even = break_even(curve_summary(curve))
    assert even == {
        "minutes": 5.0,
        "target_only": pytest.approx(0.062),
        "best_model": SOURCE_ONLY,
        "best": pytest.approx(0.06),
        "score_against": "labels",
    }
    assert break_even(curve_summary(curve), tolerance=0.01) is None


def test_bad_grids_are_refused() -> None:
    with pytest.raises(ValueError, match="seeds must be at least 1"):
        plan_curve(ExperimentConfig(), [1.0], 0)
    with pytest.raises(ValueError, match=r"distinct and ≥ 0 minutes, got \[1.0, 1.0\]"):
        plan_curve(ExperimentConfig(), [1.0, 1.0], 1)


@pytest.mark.slow
def test_dadyn_curve_writes_the_grid_and_skips_finished_cells(data_dirs, tmp_path: Path) -> None:
    out = tmp_path / "curve"
    args = [
        "curve",
        *toy_cli_args(data_dirs, out),
        *("--minutes", "0,0.3", "--seeds", "2", "--rows", "paper"),
    ]
    res = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    curve = pd.read_csv(out / "curve.csv")
    assert list(curve.columns) == list(CURVE_COLUMNS)
    at_zero = curve[curve["minutes"] == 0]
    assert set(at_zero["model"]) == {SOURCE_ONLY, "AE source head"}
    assert len(curve[curve["minutes"] == 0.3]) == 5 * 2
    cell = pd.read_csv(out / "cells" / "min0.3-seed1" / "results.csv")
    got = curve[(curve["minutes"] == 0.3) & (curve["seed"] == 1)]
    np.testing.assert_array_equal(got["rmse_vx"].to_numpy(), cell["rmse_vx"].to_numpy())
    for f in ("curve.md", "curve.png", "curve.svg"):
        assert (out / f).is_file()
    assert "Break-even" in (out / "curve.md").read_text()
    assert curve_summary(curve)["model"].iloc[0] == TARGET_ONLY
    again = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert again.exit_code == 0, again.output
    assert "cells: 0 run, 4 skipped" in again.stdout
    pd.testing.assert_frame_equal(pd.read_csv(out / "curve.csv"), curve)


def test_dadyn_curve_refuses_a_budget_too_long_before_any_cell_trains(
    data_dirs, tmp_path: Path
) -> None:
    out = tmp_path / "curve"
    args = ["curve", *toy_cli_args(data_dirs, out), *("--minutes", "0,999", "--seeds", "1")]
    res = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert res.exit_code == 1
    lines = res.output.strip().splitlines()
    assert len(lines) == 1, res.output
    assert "a training label budget of 999 min (--target-minutes) is more than" in lines[0]
    assert "give at most" in lines[0]
    assert not (out / "cells").exists()


def test_the_curve_ranks_by_the_chosen_yardstick(tmp_path: Path) -> None:
    labels = _curve({(TARGET_ONLY, 1.0): [0.10], (SOURCE_ONLY, 1.0): [0.06],
                     (TARGET_ONLY, 5.0): [0.061], (SOURCE_ONLY, 5.0): [0.06]})  # fmt: skip
    truth = {(TARGET_ONLY, 1.0): 0.05, (SOURCE_ONLY, 1.0): 0.06, (TARGET_ONLY, 5.0): 0.2,
             (SOURCE_ONLY, 5.0): 0.06}  # fmt: skip
    curve = labels.assign(
        **{
            f"{m}_true_{c}": [truth[(r.model, r.minutes)] for r in labels.itertuples()]
            for c in ("vx", "vy", "wz")
            for m in ("rmse", "mae")
        }
    )
    _, even = write_curve(curve, tmp_path / "labels", 1)
    assert even["minutes"] == 5.0 and even["score_against"] == "labels"
    _, even = write_curve(curve, tmp_path / "truth", 1, "truth")
    assert even["minutes"] == 1.0 and even["best"] == pytest.approx(0.06)
    assert "against the truth" in (tmp_path / "truth" / "curve.md").read_text()
    assert "rmse_true_vx" in pd.read_csv(tmp_path / "truth" / "curve.csv").columns
    with pytest.raises(DadynError, match="hold no score against the clean"):
        write_curve(curve, tmp_path / "clean", 1, "clean")


def test_the_curve_is_ticked_at_the_measured_minutes_in_plain_numbers() -> None:
    from dadyn.experiment.curve import curve_figure

    minutes = (0, 0.5, 1, 2, 5, 10, 20)
    summary = pd.DataFrame(
        {"model": "target-only", "minutes": m, "rmse_vx_mean": 0.02, "rmse_vx_std": 0.001}
        for m in minutes
    )
    fig = curve_figure(summary)
    fig.canvas.draw()
    (ax,) = fig.axes
    assert [t.get_text() for t in ax.get_xticklabels()] == [f"{m:g}" for m in minutes]
