"""Fin-tip label scales: the dimensionless velocities the heads can learn."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dadyn.data.dataset import build_dataset
from dadyn.data.label_scale import fin_tip_scale
from dadyn.experiment import (
    SOURCE_ONLY,
    TARGET_ONLY,
    Component,
    ExperimentConfig,
    run_experiment,
)
from dadyn.registry import registry
from dadyn.train import TrainConfig


def test_scale_against_a_direct_sum(toy_recordings) -> None:
    recs = [r for r in toy_recordings[0] if r.meta.split == "train"]
    total_u = total_w = 0.0
    count = 0
    for r in recs:
        for _, row in r.table.iterrows():
            amps = [row[f"fin{i}_amp"] for i in range(1, 5)]
            total_u += 2 * math.pi * row["fin_freq"] * sum(amps) / 4 * 0.2
            total_w += 2 * math.pi * row["fin_freq"]
            count += 1
    got = fin_tip_scale("ucat", 0.2, recs)
    assert got[0] == pytest.approx(total_u / count, rel=1e-5)
    assert got[1] == got[0]
    assert got[2] == pytest.approx(total_w / count, rel=1e-5)


def test_still_fins_have_no_scale(toy_recordings) -> None:
    rec = toy_recordings[0][0]
    still = rec.table.copy()
    for i in range(1, 5):
        still[f"fin{i}_amp"] = 0.0
    with pytest.raises(ValueError, match="the fins never move"):
        fin_tip_scale("ucat", 0.2, [type(rec)(meta=rec.meta, table=still)])


@pytest.mark.slow
def test_target_predictions_come_back_in_si(toy_recordings, toy_descriptors) -> None:
    """``similarity`` with per-robot standardisation has ``zscore``'s features and divides
    the labels by one constant per robot; multiplying the predictions back leaves the
    target-only baseline unchanged (its labels are standardised anyway), so its scores must
    match the SI run's: a missing or wrong rescale would show here."""
    src, tgt = toy_recordings
    per_robot = Component(name="similarity", params={"standardise": "per-robot"})
    si_data = build_dataset(src, tgt, descriptors=toy_descriptors)
    tip_data = build_dataset(
        src,
        tgt,
        scaler=registry("scalers").create(per_robot.name, per_robot.params),
        descriptors=toy_descriptors,
    )
    for a, b in ((si_data.source, tip_data.source), (si_data.target, tip_data.target)):
        assert np.array_equal(a.scaling.offset, b.scaling.offset)
        assert np.array_equal(a.scaling.scale, b.scaling.scale)
    fast = TrainConfig(epochs=2, batch_size=128)
    si = run_experiment(ExperimentConfig(train=fast), data=si_data)
    tip = run_experiment(ExperimentConfig(train=fast, scaler=per_robot), data=tip_data)
    scale = tip_data.target.scaling.label_scale
    fin_length = toy_descriptors[1].mean_fin_length
    train = [r for r in tgt if r.meta.split == "train"]
    assert np.array_equal(scale, fin_tip_scale("microcat", fin_length, train))
    assert scale[0] < 0.5
    cols = [c for c in si.table.columns if c != "model"]
    si_row = si.table.loc[si.table["model"] == TARGET_ONLY, cols].to_numpy(float)
    tip_row = tip.table.loc[tip.table["model"] == TARGET_ONLY, cols].to_numpy(float)
    assert np.allclose(si_row, tip_row, rtol=1e-3)
    assert not np.allclose(
        si.table.loc[si.table["model"] == SOURCE_ONLY, cols].to_numpy(float),
        tip.table.loc[tip.table["model"] == SOURCE_ONLY, cols].to_numpy(float),
        rtol=1e-2,
    )
    saved = tip.dataset_summary["scaling"]
    assert saved["scaler"]["name"] == "similarity"
    assert saved["target"]["label_scale"] == pytest.approx(scale.tolist())
