"""Scores against every yardstick: labels, clean labels and the truth, and the noise floor."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from dadyn.data.windows import WindowConfig, make_window_set
from dadyn.errors import DadynError
from dadyn.evaluate import (
    ALL_METRIC_COLUMNS,
    METRIC_COLUMNS,
    average_over_recordings,
    component_metrics,
    evaluate_recordings,
    label_noise_floor,
    metric_columns,
    require_yardstick,
    scored_recordings,
    yardsticks_of,
)

CFG = WindowConfig(length=10, stride=3, horizon=2)


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _windows(n: int = 200, *, truth_on: tuple[bool, ...] = (True, True), seed: int = 0):
    """Two recordings whose labels are the truth plus known noise; truth only where asked."""
    rng = np.random.default_rng(seed)
    samples, labels, truths = [], [], []
    for has in truth_on:
        truth = rng.normal(size=(n, 3))
        samples.append(rng.normal(size=(n, 4)))
        labels.append(truth + rng.normal(0, 0.1, size=(n, 3)))
        truths.append(truth if has else np.full((n, 3), np.nan))
    ws = make_window_set(
        samples,
        labels,
        [f"rec-{k}" for k in range(len(truth_on))],
        action_columns=slice(2, None),
        domain=1,
        config=CFG,
        times=[np.arange(n) / 50.0 for _ in truth_on],
        references={"truth": truths},
    )
    return ws, labels, truths


def _ends(ws, k: int) -> np.ndarray:
    rec = ws.by_recording()[f"rec-{k}"]
    return (rec.starts - int(ws.starts[ws.recording == k].min()) + CFG.length - 1).numpy()


def test_component_metrics_match_numpy_and_skip_unknown_references() -> None:
    rng = np.random.default_rng(3)
    y, p = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    y[:7, 1] = np.nan
    got = component_metrics(y, p, prefix="true_")
    assert got["rmse_true_vx"] == pytest.approx(_rms(y[:, 0] - p[:, 0]))
    assert got["mae_true_vy"] == pytest.approx(np.mean(np.abs(y[7:, 1] - p[7:, 1])))
    assert list(got) == metric_columns("truth")


def test_a_component_a_row_does_not_estimate_scores_nan() -> None:
    y = np.ones((5, 3))
    p = np.full((5, 3), np.nan)
    p[:, 2] = 2.0
    got = component_metrics(y, p)
    assert np.isnan(got["rmse_vx"]) and np.isnan(got["mae_vy"])
    assert got["rmse_wz"] == pytest.approx(1.0)
    p[0, 2] = np.nan
    with pytest.raises(ValueError, match="wz: 1 predictions are not finite"):
        component_metrics(y, p)


def test_each_recording_is_scored_against_labels_and_truth_on_the_same_windows() -> None:
    ws, labels, truths = _windows()

    def perfect(w):
        return w.reference("truth").numpy()

    table = evaluate_recordings("m", perfect, ws)
    assert list(table.columns) == ["model", "recording", *METRIC_COLUMNS, *metric_columns("truth")]
    for k in range(2):
        row = table.iloc[k]
        ends = _ends(ws, k)
        assert row["rmse_true_vx"] == pytest.approx(0.0, abs=1e-6)
        want = _rms(labels[k][ends, 0] - truths[k][ends, 0])
        assert row["rmse_vx"] == pytest.approx(want, rel=1e-5)


def test_the_noise_floor_is_the_labels_error_against_the_truth() -> None:
    ws, labels, truths = _windows()
    floor = label_noise_floor(ws)
    want = np.mean([_rms(labels[k][_ends(ws, k), 2] - truths[k][_ends(ws, k), 2]) for k in (0, 1)])
    assert floor["truth"]["rmse_wz"] == pytest.approx(want, rel=1e-5)
    assert 0.07 < floor["truth"]["rmse_vx"] < 0.13
    assert set(floor) == {"truth"}


def test_truth_on_some_recordings_is_scored_on_those_and_counted() -> None:
    ws, _, _ = _windows(truth_on=(True, False))
    table = evaluate_recordings("m", lambda w: w.y().numpy(), ws)
    assert table.loc[1, metric_columns("truth")].isna().all()
    assert table.loc[0, metric_columns("truth")].notna().all()
    mean = average_over_recordings(table)
    assert mean.loc[0, "rmse_true_vx"] == pytest.approx(table.loc[0, "rmse_true_vx"])
    assert scored_recordings(table) == {"labels": 2, "truth": 1}


def test_without_references_only_the_label_columns_exist() -> None:
    ws, _, _ = _windows()
    ws.references.clear()
    table = evaluate_recordings("m", lambda w: w.y().numpy(), ws)
    assert yardsticks_of(table) == ["labels"]
    assert [c for c in table.columns if c in ALL_METRIC_COLUMNS] == METRIC_COLUMNS


def test_a_missing_yardstick_is_one_line_naming_its_columns() -> None:
    with pytest.raises(DadynError) as err:
        require_yardstick(["labels"], "clean", what="the results in runs/x")
    text = str(err.value)
    assert "\n" not in text
    assert "runs/x hold no score against the clean" in text
    assert "clean_vx, clean_vy, clean_wz" in text
    with pytest.raises(DadynError, match="unknown yardstick 'truht'"):
        require_yardstick(["labels"], "truht")
    assert require_yardstick(["labels", "truth"], "truth") == "truth"


def test_yardsticks_of_reads_a_comparison_table() -> None:
    cols = {f"{c}_mean": [0.0] for c in METRIC_COLUMNS + metric_columns("clean")}
    assert yardsticks_of(pd.DataFrame(cols), "_mean") == ["labels", "clean"]
