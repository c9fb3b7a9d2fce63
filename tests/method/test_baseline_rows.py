"""The rows that need no network: the gyro, the source's mean label, a ridge on the window."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.linear_model import Ridge

from dadyn.data.dataset import build_dataset
from dadyn.data.recording import Recording
from dadyn.experiment import (
    BASELINE_ROWS,
    GYRO,
    MEAN,
    RIDGE,
    ExperimentConfig,
    GyroRow,
    MeanRow,
    RidgeRow,
    run_experiment,
)
from dadyn.experiment.baseline_rows import RIDGE_ALPHAS

ZSCORE = ExperimentConfig(rows="baselines")
SIMILARITY = ExperimentConfig(
    rows="baselines",
    scaler={"name": "similarity", "params": {"standardise": "per-robot"}},
)


def _with_truth(recs: list[Recording], seed: int) -> list[Recording]:
    """The toy recordings with their exact velocity as ``true_*`` and labels 0.02 off it (the
    toy gyro_z is the true yaw rate plus noise of std 0.05)."""
    rng = np.random.default_rng(seed)
    out = []
    for r in recs:
        table = r.table.copy()
        for c in ("vx", "vy", "wz"):
            table[f"true_{c}"] = table[c]
            table[c] = table[c] + rng.normal(0, 0.02, len(table))
        out.append(Recording(meta=r.meta, table=table))
    return out


@pytest.fixture(scope="module")
def truth_data(toy_recordings, toy_descriptors):
    src, tgt = (_with_truth(r, k) for k, r in enumerate(toy_recordings))
    return {
        scaler: build_dataset(
            src,
            tgt,
            scaler=scaler,
            source_name="ucat",
            target_name="microcat",
            descriptors=toy_descriptors,
        )
        for scaler in ("zscore", "similarity")
    }


@pytest.fixture(scope="module")
def truth_recordings(toy_recordings):
    return [_with_truth(r, k) for k, r in enumerate(toy_recordings)]


@pytest.mark.parametrize("config", [ZSCORE, SIMILARITY], ids=["zscore", "similarity"])
def test_the_gyro_row_is_the_last_samples_raw_gyro_z(config, truth_data, truth_recordings) -> None:
    data = truth_data[config.scaler.name]
    res = run_experiment(config, data=data)
    tests = {r.recording_id: r.table for r in truth_recordings[1] if r.meta.split == "test"}
    split = data.target.splits["test"]
    for rid, pred in res.predictions[GYRO].items():
        test = split.labelled().by_recording()[rid]
        first = int(split.starts[split.recording == split.recording_ids.index(rid)].min())
        ends = (test.starts - first + test.config.length - 1).numpy()
        want = tests[rid]["gyro_z"].to_numpy()[ends]
        np.testing.assert_allclose(pred[:, 2], want, rtol=1e-5, atol=1e-6)
        assert np.isnan(pred[:, :2]).all()
    row = res.table.set_index("model").loc[GYRO]
    assert np.isnan(row["rmse_vx"]) and np.isnan(row["rmse_true_vy"])
    assert row["rmse_true_wz"] == pytest.approx(0.05, rel=0.15)
    assert row["rmse_wz"] > row["rmse_true_wz"]


def test_the_mean_row_is_the_source_training_mean_in_the_targets_units(truth_data) -> None:
    data = truth_data["similarity"]
    res = run_experiment(SIMILARITY, data=data)
    src = data.source.splits["train"].labelled()
    dimless = src.y().numpy() / data.source.scaling.label_scale
    dimless = dimless.mean(axis=0)
    want = dimless * data.target.scaling.label_scale
    for pred in res.predictions[MEAN].values():
        np.testing.assert_allclose(pred, np.tile(want, (len(pred), 1)), rtol=1e-5)


def test_the_ridge_row_matches_a_ridge_fitted_by_hand(truth_data) -> None:
    data = truth_data["zscore"]
    res = run_experiment(ZSCORE, data=data)
    alphas = {c: res.diagnostics[RIDGE][f"alpha_{c}"] for c in ("vx", "vy", "wz")}
    assert set(alphas.values()) <= set(RIDGE_ALPHAS)
    train = data.target.splits["train"].labelled()
    x = train.x().flatten(1).numpy().astype(np.float64)
    mu, sd = x.mean(0), x.std(0)
    sd[sd == 0] = 1.0
    test = data.target.splits["test"].labelled().by_recording()
    rid = next(iter(test))
    xt = (test[rid].x().flatten(1).numpy().astype(np.float64) - mu) / sd
    for j, c in enumerate(("vx", "vy", "wz")):
        ridge = Ridge(alpha=alphas[c]).fit((x - mu) / sd, train.y().numpy()[:, j])
        np.testing.assert_allclose(res.predictions[RIDGE][rid][:, j], ridge.predict(xt), atol=2e-4)
    table = res.table.set_index("model")
    assert table.loc[RIDGE, "rmse_vx"] < table.loc[MEAN, "rmse_vx"]


def test_only_the_gyro_learns_nothing() -> None:
    assert [type(r) for r in BASELINE_ROWS] == [GyroRow, MeanRow, RidgeRow]
    assert GyroRow(GYRO, ()).trains_on == ()
    assert GyroRow.predicts == ("wz",) and MeanRow.predicts == ("vx", "vy", "wz")
    with pytest.raises(ValueError, match="trains_on must name"):
        RidgeRow("r", ())
