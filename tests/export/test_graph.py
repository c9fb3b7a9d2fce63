"""The exported graph's parts against the pipeline they replace."""

from __future__ import annotations

import numpy as np
import torch

from dadyn.data.features import SENSOR_FEATURES, features
from dadyn.export.graph import RawFeatures, input_columns, probe_head
from tests.method.toy import toy_recording


def test_raw_features_equal_the_pipelines() -> None:
    table = toy_recording("microcat", "test-000", "test").table
    names = [
        "pressure", "gyro_z", "fin1_amp", "sin(fin1_offset)", "cos(fin1_offset)",
        "cos(fin2_offset)", "fin_freq",
    ]  # fmt: skip
    cols = input_columns(names)
    assert cols == ["pressure", "gyro_z", "fin1_amp", "fin1_offset", "fin2_offset", "fin_freq"]
    mean, scale = np.arange(1.0, 8.0), np.linspace(0.5, 2.0, 7)
    layer = RawFeatures(cols, names, mean, scale)
    raw = torch.from_numpy(table[cols].to_numpy(np.float64).copy())[None]
    full = features(table)
    fins = [[f"fin{i}_amp", f"sin(fin{i}_offset)", f"cos(fin{i}_offset)"] for i in range(1, 5)]
    all_names = [*SENSOR_FEATURES, *(n for fin in fins for n in fin), "fin_freq"]
    want = full[:, [all_names.index(n) for n in names]]
    np.testing.assert_allclose(layer(raw)[0].numpy(), (want - mean) / scale, rtol=1e-6, atol=1e-6)


def test_probe_head_equals_the_sklearn_pipeline() -> None:
    from sklearn.linear_model import Ridge
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    rng = np.random.default_rng(0)
    z = rng.normal(3.0, 2.0, (200, 6))
    y = z @ rng.normal(size=(6, 3)) + rng.normal(size=(200, 3))
    pipe = make_pipeline(StandardScaler(), Ridge(alpha=0.3)).fit(z, y)
    out = np.array([2.0, 2.0, 0.5])
    head = probe_head(pipe[0].mean_, pipe[0].scale_, pipe[1].coef_, pipe[1].intercept_, out)
    got = head(torch.from_numpy(z)).numpy()
    np.testing.assert_allclose(got, pipe.predict(z) * out, rtol=1e-5, atol=1e-5)
