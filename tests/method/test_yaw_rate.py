"""``head.wz_from``: the rows' yaw rate from the model, the gyro plus a residual, or the gyro."""

from __future__ import annotations

import numpy as np
import pytest

from dadyn.experiment import GYRO, MEAN, TARGET_ONLY, ExperimentConfig, run_experiment
from dadyn.experiment.row_sets import BaselineRows
from dadyn.experiment.rows import SupervisedRow
from dadyn.train import TrainConfig


def _gyro_at_ends(data, rid: str) -> np.ndarray:
    split = data.target.splits["test"]
    ws = split.labelled().by_recording()[rid]
    j = data.target.feature_names.index("gyro_z")
    ends = ws.starts + ws.config.length - 1
    sc = data.target.scaling
    return ws.samples[ends, j].double().numpy() * sc.scale[j] + sc.offset[j]


def _config(wz_from: str) -> ExperimentConfig:
    return ExperimentConfig(
        train=TrainConfig(epochs=1, batch_size=128),
        head={"wz_from": wz_from},
    )


def test_gyro_replaces_the_rows_yaw_rate_and_keeps_vx(toy_data) -> None:
    rows = [SupervisedRow(TARGET_ONLY, ("target",), seed_offset=1)]
    model = run_experiment(_config("model"), data=toy_data, rows=rows)
    gyro = run_experiment(_config("gyro"), data=toy_data, rows=rows)
    for rid, pred in gyro.predictions[TARGET_ONLY].items():
        np.testing.assert_allclose(pred[:, 2], _gyro_at_ends(toy_data, rid), rtol=1e-5, atol=1e-6)
        np.testing.assert_array_equal(pred[:, :2], model.predictions[TARGET_ONLY][rid][:, :2])


def test_gyro_residual_learns_the_label_less_the_gyro(toy_data) -> None:
    res = run_experiment(_config("gyro-residual"), data=toy_data, rows=BaselineRows().specs())
    src = toy_data.source
    train = src.splits["train"].labelled()
    j = src.feature_names.index("gyro_z")
    ends = train.starts + train.config.length - 1
    gyro = train.samples[ends, j].double().numpy() * src.scaling.scale[j] + src.scaling.offset[j]
    residual = float(np.mean(train.y().numpy()[:, 2] - gyro))
    for rid, pred in res.predictions[MEAN].items():
        np.testing.assert_allclose(pred[:, 2], _gyro_at_ends(toy_data, rid) + residual, atol=1e-4)
        np.testing.assert_allclose(pred[:, 0], train.y().numpy()[:, 0].mean(), rtol=1e-4)
    for rid, pred in res.predictions[GYRO].items():
        np.testing.assert_allclose(pred[:, 2], _gyro_at_ends(toy_data, rid), rtol=1e-5, atol=1e-6)


def test_selection_reads_the_real_labels_under_a_residual(toy_data) -> None:
    res = run_experiment(_config("gyro-residual"), data=toy_data, rows=BaselineRows().specs())
    labels = res.selection_inputs["source_val/labels"]
    val = toy_data.source.splits["val"].labelled()
    np.testing.assert_array_equal(labels, val.y().numpy()[: len(labels)])


def test_an_unknown_source_is_refused() -> None:
    with pytest.raises(ValueError, match="wz_from"):
        ExperimentConfig(head={"wz_from": "camera"})
