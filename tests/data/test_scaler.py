"""The scaler interface: scalings, their checks and the standardisation they share."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dadyn.data.features import features
from dadyn.data.scaler import ScalerInput, Scaling, scaler_input, standardisation
from dadyn.errors import DadynError
from dadyn.testing import scaler_inputs
from tests.method.toy import toy_robot_recordings


def test_scaling_maps_and_inverts() -> None:
    s = Scaling(offset=[1.0, -2.0], scale=[2.0, 0.5], label_scale=[0.1, 0.1, 2.0])
    x = np.array([[3.0, -1.0], [1.0, -2.0]])
    np.testing.assert_array_equal(s.features(x), [[1.0, 2.0], [0.0, 0.0]])
    np.testing.assert_allclose(s.inverse_features(s.features(x)), x)
    y = np.array([[0.2, -0.1, 1.0]], np.float32)
    np.testing.assert_allclose(s.labels(y), [[2.0, -1.0, 0.5]], rtol=1e-6)
    np.testing.assert_allclose(s.inverse_labels(s.labels(y)), y, rtol=1e-6)


def test_scaling_reloads_exactly() -> None:
    rng = np.random.default_rng(0)
    s = Scaling(rng.normal(size=5), rng.uniform(0.1, 3, 5), rng.uniform(0.1, 3, 3), {"u": 0.3})
    back = Scaling.from_dict(json.loads(json.dumps(s.to_dict())))
    assert back.equals(s) and back.stats == {"u": 0.3}


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"offset": [0.0, 0.0], "scale": [1.0, 0.0]}, "scale must be positive"),
        ({"offset": [0.0, np.nan], "scale": [1.0, 1.0]}, "offset is not finite"),
        ({"offset": [0.0], "scale": [1.0, 1.0]}, r"scale has shape \(2,\), expected \(1,\)"),
        ({"offset": [[0.0]], "scale": [1.0]}, r"offset must be one number per feature"),
        (
            {"offset": [0.0], "scale": [1.0], "label_scale": [1.0, np.inf, 1.0]},
            "label scale is not finite",
        ),
        ({"offset": [0.0], "scale": [1.0], "label_scale": [1.0, 0.0, 1.0]}, "must be positive"),
    ],
)
def test_a_scaling_that_would_divide_by_zero_or_give_nan_is_refused(kwargs, message) -> None:
    with pytest.raises(DadynError, match=message):
        Scaling(**kwargs)


def test_constant_column_is_refused_with_robot_column_and_scaler() -> None:
    x = np.random.default_rng(1).normal(size=(100, 3))
    x[:, 1] = 4.0
    with pytest.raises(DadynError) as err:
        standardisation(x, ["a", "b", "c"], robot="microcat", scaler="zscore")
    msg = str(err.value)
    assert "robot 'microcat'" in msg and "'b' (= 4)" in msg and "scaler 'zscore'" in msg
    assert "\n" not in msg


def test_standardisation_is_sklearns() -> None:
    x = np.random.default_rng(2).normal(3.0, 2.0, size=(500, 4))
    mean, std = standardisation(x, list("abcd"), robot="r", scaler="s")
    np.testing.assert_allclose(mean, x.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(std, x.std(axis=0), rtol=1e-12)


def test_input_reads_fin_commands_from_the_features() -> None:
    recs = [r for r in toy_robot_recordings("ucat", gain=1.0, seed=3) if r.meta.split == "train"]
    inp = scaler_input("ucat", recs)
    amp, freq = inp.fin_commands(recs[0].recording_id)
    table = recs[0].table
    np.testing.assert_array_equal(amp[:, 2], table["fin3_amp"].to_numpy())
    np.testing.assert_array_equal(freq[:, 0], table["fin_freq"].to_numpy())
    np.testing.assert_array_equal(inp.features, np.concatenate([features(r.table) for r in recs]))


def test_input_refuses_no_recordings_and_wrong_widths() -> None:
    src, _ = scaler_inputs()
    with pytest.raises(DadynError, match="robot 'x': no training recordings"):
        ScalerInput("x", src.feature_names, {})
    with pytest.raises(DadynError, match=r"recording 'r' has features of shape \(3, 2\)"):
        ScalerInput("x", src.feature_names, {"r": np.zeros((3, 2))})
    with pytest.raises(DadynError, match="robot 'robot0' has no feature 'depth'"):
        src.index("depth")
