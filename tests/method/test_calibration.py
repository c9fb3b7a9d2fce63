"""Label-free calibration: conformal quantiles, the refusal before training, runs with a std."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from dadyn.errors import DadynError
from dadyn.experiment import TARGET_ONLY, ExperimentConfig, run_experiment
from dadyn.experiment.calibration import conformal_quantile, factors, min_windows
from dadyn.experiment.rows import SOURCE_ONLY, SupervisedRow
from dadyn.train import TrainConfig

TINY = {"name": "deepvl", "params": {"members": 2, "hidden": 4, "layers": 1}}


def test_the_split_quantile_is_the_ceil_n_plus_one_level_th_score() -> None:
    scores = np.arange(1.0, 20.0)  # 19 scores
    assert conformal_quantile(scores, 0.9) == 18.0  # ⌈20·0.9⌉ = 18
    assert conformal_quantile(scores, 0.95) == 19.0
    assert math.isinf(conformal_quantile(scores[:5], 0.9))


def test_equal_weights_give_the_split_quantile() -> None:
    rng = np.random.default_rng(0)
    scores = rng.exponential(size=199)
    for level in (0.5, 0.9, 0.95):
        weighted = conformal_quantile(scores, level, np.full(199, 3.0))
        assert weighted == conformal_quantile(scores, level)


def test_weights_move_the_quantile_towards_the_heavy_scores() -> None:
    scores = np.arange(100.0)
    weights = np.where(scores >= 50, 10.0, 1.0)
    brute = sorted(zip(scores, weights, strict=True))
    total = weights.sum() + weights.mean()
    acc = 0.0
    for r, w in brute:
        acc += w
        if acc / total >= 0.5:
            want = r
            break
    assert conformal_quantile(scores, 0.5, weights) == want > 49


def test_min_windows_is_the_fewest_with_a_finite_quantile() -> None:
    for level in (0.5, 0.9, 0.95, 0.99):
        n = min_windows(level)
        assert math.isfinite(conformal_quantile(np.ones(n), level))
        assert math.isinf(conformal_quantile(np.ones(n - 1), level))


def test_factors_make_the_interval_the_conformal_one() -> None:
    scores = np.abs(np.random.default_rng(1).normal(scale=2.0, size=(5000, 3)))
    scores[:, 2] = np.nan
    scale, unbounded = factors(scores, 0.9, None)
    assert scale[:2] == pytest.approx([2.0, 2.0], rel=0.05)
    assert math.isnan(scale[2]) and not unbounded.any()


def test_an_unknown_calibration_is_refused_naming_the_option() -> None:
    with pytest.raises(ValidationError, match="calibration"):
        ExperimentConfig(calibration="conformal")


def test_too_few_validation_windows_for_the_level_are_refused_before_training(toy_data) -> None:
    n = len(toy_data.source.splits["val"].labelled())
    level = 1 - 1 / (n + 2)
    cfg = ExperimentConfig(calibration="split", calibration_level=level, baseline_encoder=TINY)
    with pytest.raises(DadynError, match=r"^calibration=split at calibration_level=.* needs at "):
        run_experiment(cfg, data=toy_data, rows=[SupervisedRow(TARGET_ONLY, ("target",))])


@pytest.fixture(scope="module")
def runs(toy_data) -> dict[str, object]:
    rows = [SupervisedRow(SOURCE_ONLY, ("source",), seed_offset=3)]
    out = {}
    for method in ("none", "split", "weighted"):
        cfg = ExperimentConfig(
            train=TrainConfig(epochs=2, batch_size=128), baseline_encoder=TINY, calibration=method
        )
        out[method] = run_experiment(cfg, data=toy_data, rows=rows)
    return out


def test_calibration_scales_the_std_and_keeps_the_predictions(runs) -> None:
    none, split = runs["none"], runs["split"]
    stats = split.diagnostics[SOURCE_ONLY]
    for rid, std in split.stds[SOURCE_ONLY].items():
        np.testing.assert_array_equal(
            split.predictions[SOURCE_ONLY][rid], none.predictions[SOURCE_ONLY][rid]
        )
        want = none.stds[SOURCE_ONLY][rid] * [stats[f"calibration_{c}"] for c in ("vx", "vy", "wz")]
        np.testing.assert_allclose(std, want, rtol=1e-5)
    assert "calibration_vx" in runs["weighted"].diagnostics[SOURCE_ONLY]


@pytest.mark.parametrize("method", ["split", "weighted"])
def test_the_calibrated_interval_covers_the_level_on_the_source_validation(
    toy_data, method
) -> None:
    from scipy.stats import norm

    from dadyn.experiment import RowContext, label_scales
    from dadyn.experiment.calibration import calibrated
    from dadyn.experiment.rows import FittedRow
    from dadyn.progress import NullReporter

    cfg = ExperimentConfig(calibration=method, calibration_level=0.9)
    ctx = RowContext(cfg, toy_data, NullReporter(), label_scales(toy_data))
    val = toy_data.source.splits["val"].labelled()
    row = FittedRow(
        predict=lambda ws: np.zeros((len(ws), 3), np.float32),
        predict_std=lambda ws: np.full((len(ws), 3), 0.01, np.float32),
    )
    out = calibrated(row, ctx)
    inside = np.abs(val.y().numpy()) <= norm.ppf(0.95) * out.predict_std(val) * (1 + 1e-6)
    if method == "split":
        assert (inside.mean(axis=0) >= 0.9).all()
        assert (inside.mean(axis=0) <= 0.9 + 2 / len(val)).all()
    else:
        assert np.isfinite(out.predict_std(val)).all()
        assert set(out.stats) >= {"calibration_vx", "calibration_vy", "calibration_ess"}


def test_the_table_has_nll_and_coverage_for_the_row_with_a_std(runs) -> None:
    table = runs["split"].table
    for col in ("nll_vx", "cover50_vy", "cover90_wz", "cover95_vx"):
        assert col in table.columns and np.isfinite(table[col]).all()
    assert 0 <= table["cover90_vx"].iloc[0] <= 1
