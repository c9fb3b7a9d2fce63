"""Estimator: streaming equals batch, the NaN rule, bad samples."""

from __future__ import annotations

import numpy as np
import pytest

import dadyn
from dadyn.data.io import read_recording
from dadyn.export import Estimator, InputMismatchError, Velocity
from dadyn.export.gaps import GapRule
from dadyn.export.metadata import ExportMeta

T = 4


class MeanOfFirstColumn:
    """A stand-in backend: the window's mean of column 0, and the window's last value of
    column 1, so a test can tell which samples a window held."""

    def __init__(self) -> None:
        self.meta = ExportMeta(
            format="onnx",
            model="fake",
            robot="toy",
            input_columns=["gyro_z", "fin1_amp"],
            input_units=["rad/s", "rad"],
            feature_names=["gyro_z", "fin1_amp"],
            sample_rate=50.0,
            window_length=T,
            scaler="zscore",
            label_scale=(1.0, 1.0, 1.0),
            run_config_hash="0",
            dadyn_version="0",
        )

    def run(self, windows: np.ndarray) -> np.ndarray:
        return np.stack(
            [windows[:, :, 0].mean(1), windows[:, -1, 1], np.zeros(len(windows))], axis=1
        ).astype(np.float32)


def _fake(max_gap: int = 2) -> Estimator:
    return Estimator(MeanOfFirstColumn(), max_gap=max_gap)


def test_first_estimate_comes_with_the_first_full_window() -> None:
    est = _fake()
    outs = [est.update([float(i), 0.0]) for i in range(1, 7)]
    assert outs[: T - 1] == [None] * (T - 1)
    assert outs[T - 1] == Velocity(2.5, 0.0, 0.0)
    assert outs[T] == Velocity(3.5, 0.0, 0.0)
    assert outs[T + 1] == Velocity(4.5, 0.0, 0.0)


def test_short_gap_is_held_per_column() -> None:
    est = _fake(max_gap=2)
    for i in range(1, 5):
        est.update([float(i), 10.0 * i])
    held = est.update([np.nan, 50.0])
    assert held == Velocity((2 + 3 + 4 + 4) / 4, 50.0, 0.0)
    held = est.update({"gyro_z": np.nan, "fin1_amp": np.nan})
    assert held == Velocity((3 + 4 + 4 + 4) / 4, 50.0, 0.0)


def test_long_gap_stops_estimates_until_the_window_is_clean() -> None:
    est = _fake(max_gap=2)
    for i in range(1, 5):
        est.update([float(i), 0.0])
    gap = [est.update([np.nan, 0.0]) for _ in range(3)]
    assert gap[:2] != [None, None] and gap[2] is None
    after = [est.update([float(i), 0.0]) for i in range(10, 10 + T)]
    assert after[: T - 1] == [None] * (T - 1)
    assert after[T - 1] == Velocity(11.5, 0.0, 0.0)


def test_nan_before_any_value_gives_no_estimate() -> None:
    est = _fake(max_gap=5)
    outs = [est.update([np.nan, 1.0])] + [est.update([1.0, 1.0]) for _ in range(T)]
    assert outs[:T] == [None] * T
    assert outs[T] == Velocity(1.0, 1.0, 0.0)


def test_gap_rule_refuses_a_negative_max_gap() -> None:
    with pytest.raises(ValueError, match="max_gap must be at least 0 samples, got -1"):
        GapRule(2, T, -1)


def test_bad_samples_name_the_columns() -> None:
    est = _fake()
    with pytest.raises(InputMismatchError, match="sample lacks column\\(s\\) fin1_amp that"):
        est.update({"gyro_z": 1.0})
    with pytest.raises(InputMismatchError, match="in this order: gyro_z, fin1_amp"):
        est.update([1.0, 2.0, 3.0])


@pytest.mark.slow
@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_streaming_equals_batch_through_gaps(exported, data_dirs, fmt) -> None:
    est = Estimator.load(exported[("AE source head", fmt)], max_gap=3)
    samples = read_recording(data_dirs[1] / "test-001.parquet").table[est.columns].to_numpy()
    samples = samples[:400].copy()
    samples[100:102, 0] = np.nan
    samples[200:206, 3] = np.nan
    batch = est.estimate(samples)
    stream = [est.update(row) for row in samples]
    none = np.array([v is None for v in stream])
    np.testing.assert_array_equal(none, np.isnan(batch).any(axis=1))
    assert none[:49].all() and not none[49:203].any()
    assert none[203:255].all() and not none[255:].any()
    got = np.array([[v.vx, v.vy, v.wz] for v in stream if v is not None])
    np.testing.assert_allclose(got, batch[~none], atol=1e-6, rtol=0)
    assert np.isfinite(got).all()


def test_dadyn_exposes_the_estimator_lazily() -> None:
    assert dadyn.Estimator is Estimator
    with pytest.raises(AttributeError, match="no attribute 'Estimatr'"):
        _ = dadyn.Estimatr
