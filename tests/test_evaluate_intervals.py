"""NLL and interval coverage of rows that give a std (:mod:`dadyn.evaluate`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dadyn.errors import DadynError
from dadyn.evaluate import (
    ALL_INTERVAL_COLUMNS,
    average_over_recordings,
    check_std,
    component_intervals,
    interval_columns,
)


def test_the_columns_follow_the_yardstick_prefixes() -> None:
    assert interval_columns("labels")[:4] == ["nll_vx", "cover50_vx", "cover90_vx", "cover95_vx"]
    assert "cover90_true_vy" in interval_columns("truth")
    assert "nll_clean_wz" in ALL_INTERVAL_COLUMNS


def test_nll_and_coverage_against_a_direct_computation() -> None:
    rng = np.random.default_rng(0)
    y = rng.normal(size=(4000, 3))
    pred = np.zeros_like(y)
    std = np.full_like(y, 2.0)
    out = component_intervals(y, pred, std)
    for j, c in enumerate(("vx", "vy", "wz")):
        nll = np.mean(0.5 * math.log(2 * math.pi * 4.0) + y[:, j] ** 2 / 8.0)
        assert out[f"nll_{c}"] == pytest.approx(nll, rel=1e-9)
        assert out[f"cover50_{c}"] == np.mean(np.abs(y[:, j]) <= 0.6744897501960817 * 2.0)
        # y ~ N(0, 1) inside ±1.6449·2 = ±3.29: a fraction of about 0.999
        assert out[f"cover90_{c}"] > 0.99


def test_unknown_references_and_rows_without_std_score_nan() -> None:
    y = np.array([[1.0, np.nan, 0.0]] * 5)
    out = component_intervals(y, np.zeros_like(y), None)
    assert all(math.isnan(v) for v in out.values())
    out = component_intervals(y, np.zeros_like(y), np.ones_like(y), "true_")
    assert (
        math.isnan(out["nll_true_vy"])
        and out["cover95_true_vx"] == 1.0
        and out["cover50_true_vx"] == 0.0
    )


@pytest.mark.parametrize("bad", [0.0, -1.0, np.inf])
def test_a_std_that_is_not_finite_and_positive_is_refused(bad: float) -> None:
    std = np.ones((4, 3))
    std[2, 1] = bad
    with pytest.raises(DadynError, match=r"^row: std_vy has 1 of 4 values that are not finite"):
        check_std(std, "row")


def test_a_component_without_std_is_allowed() -> None:
    std = np.ones((4, 3))
    std[:, 2] = np.nan
    check_std(std, "row")


def test_interval_columns_are_averaged_over_recordings() -> None:
    import pandas as pd

    frame = pd.DataFrame(
        {"model": ["a", "a", "b"], "recording": ["r1", "r2", "r1"], "rmse_vx": [1.0, 3.0, 2.0]}
    )
    frame["cover90_vx"] = [0.8, 1.0, np.nan]
    table = average_over_recordings(frame)
    assert table["cover90_vx"].iloc[0] == pytest.approx(0.9)
    assert math.isnan(table["cover90_vx"].iloc[1])
