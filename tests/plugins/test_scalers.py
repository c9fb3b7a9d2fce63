"""The built-in scalers: conformance, each against a reference computed another way, and the
similarity scaler against the scaling laws it encodes."""

from __future__ import annotations

import numpy as np
import pytest
from dadyn_scalers.similarity import G0, SimilarityConfig, SimilarityScaler

from dadyn.data.scaler import ScalerInput
from dadyn.errors import DadynError
from dadyn.registry import registry
from dadyn.testing import check_scaler, scaler_inputs

SIMILARITY_VARIANTS = [
    {},
    {"standardise": "pooled"},
    {"standardise": "per-robot"},
    {"rate": "speed-over-length", "acceleration": "gravity"},
]


@pytest.mark.parametrize("name", ["zscore", "pooled", "source", "similarity"])
def test_built_in_scalers_conform(name: str) -> None:
    check_scaler(registry("scalers").load(name))


@pytest.mark.parametrize("params", SIMILARITY_VARIANTS)
def test_similarity_variants_conform(params: dict[str, str]) -> None:
    check_scaler(SimilarityScaler, SimilarityConfig(**params))


def _fit(name: str, **params: object):
    src, tgt = scaler_inputs()
    return (src, tgt), registry("scalers").create(name, params).fit(src, tgt)


def test_zscore_standardises_each_robot_by_its_own_statistics() -> None:
    inputs, scalings = _fit("zscore")
    for inp, s in zip(inputs, scalings, strict=True):
        z = s.features(inp.features)
        np.testing.assert_allclose(z.mean(axis=0), 0.0, atol=1e-10)
        np.testing.assert_allclose(z.std(axis=0), 1.0, rtol=1e-10)
        np.testing.assert_array_equal(s.label_scale, np.ones(3, np.float32))


def test_pooled_standardises_both_robots_together() -> None:
    (src, tgt), (a, b) = _fit("pooled")
    both = np.concatenate([src.features, tgt.features])
    assert a.equals(b)
    np.testing.assert_allclose(a.offset, both.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(a.scale, both.std(axis=0), rtol=1e-12)


def test_source_scales_the_target_with_the_sources_statistics() -> None:
    (src, tgt), (a, b) = _fit("source")
    zs = registry("scalers").create("zscore").fit(src, tgt)
    assert a.equals(b) and a.equals(zs[0]) and not b.equals(zs[1])


def _similar_copy(src: ScalerInput, k: float, length_ratio: float) -> ScalerInput:
    """``src`` as a geometrically similar robot would record it: lengths × ``length_ratio``,
    flapping ``k`` times as fast, so the fin-tip speed goes × k·length_ratio, rates × k,
    accelerations × (speed × rate) and pressure swings × length (the same depth in body
    lengths); angles and amplitudes unchanged."""
    desc = src.descriptor
    assert desc is not None
    fins = tuple(f.model_copy(update={"length": f.length * length_ratio}) for f in desc.fins)
    scaled = desc.model_copy(update={"length": desc.length * length_ratio, "fins": fins})
    factor = {"gyro": k, "acc": k * k * length_ratio, "fin_freq": k}
    recs = {}
    for rid, x in src.recordings.items():
        y = x.copy()
        for j, name in enumerate(src.feature_names):
            for prefix, f in factor.items():
                if name.startswith(prefix):
                    y[:, j] = x[:, j] * f
        p = src.index("pressure")
        y[:, p] = 100_000.0 + (x[:, p] - src.column("pressure").mean()) * length_ratio
        recs[rid] = y
    return ScalerInput("copy", src.feature_names, recs, scaled)


@pytest.mark.parametrize("params", [{}, {"standardise": "pooled"}])
def test_a_similar_copy_sees_the_same_features_and_labels(params: dict[str, str]) -> None:
    """The scaling laws, exactly: a robot half the size flapping 1.7× as fast is, in the
    similarity scaler's units, the same robot."""
    src, _ = scaler_inputs()
    copy = _similar_copy(src, k=1.7, length_ratio=0.5)
    a, b = SimilarityScaler(SimilarityConfig(**params)).fit(src, copy)
    np.testing.assert_allclose(b.features(copy.features), a.features(src.features), atol=1e-9)
    np.testing.assert_allclose(b.label_scale / a.label_scale, [0.85, 0.85, 1.7], rtol=1e-5)
    zs = registry("scalers").create("zscore").fit(src, copy)
    np.testing.assert_array_equal(zs[1].label_scale / zs[0].label_scale, np.ones(3))


def test_similarity_labels_are_fin_tip_speed_and_flapping_rate() -> None:
    src, tgt = scaler_inputs()
    _, s = SimilarityScaler().fit(src, tgt)
    amp, freq = zip(*(tgt.fin_commands(r) for r in tgt.recordings), strict=True)
    amp, freq = np.concatenate(amp), np.concatenate(freq)
    assert tgt.descriptor is not None
    u_ref = np.mean(2 * np.pi * freq * amp) * tgt.descriptor.mean_fin_length
    np.testing.assert_allclose(s.label_scale, [u_ref, u_ref, np.mean(2 * np.pi * freq)], rtol=1e-6)
    np.testing.assert_allclose(s.stats["f_ref"], freq.mean(), rtol=1e-12)


def test_similarity_rate_and_acceleration_choices() -> None:
    src, tgt = scaler_inputs()
    cfg = SimilarityConfig(rate="speed-over-length", acceleration="gravity")
    _, s = SimilarityScaler(cfg).fit(src, tgt)
    assert tgt.descriptor is not None
    assert s.stats["w_ref"] == pytest.approx(s.stats["u_ref"] / tgt.descriptor.length)
    assert s.stats["a_ref"] == G0
    assert s.label_scale[2] == pytest.approx(s.stats["w_ref"], rel=1e-6)
    _, fin = SimilarityScaler().fit(src, tgt)
    assert fin.stats["a_ref"] == pytest.approx(fin.stats["u_ref"] * fin.stats["w_ref"])


def test_per_robot_similarity_has_zscores_features() -> None:
    src, tgt = scaler_inputs()
    per = SimilarityScaler(SimilarityConfig(standardise="per-robot")).fit(src, tgt)
    zs = registry("scalers").create("zscore").fit(src, tgt)
    for a, b in zip(per, zs, strict=True):
        np.testing.assert_array_equal(a.offset, b.offset)
        np.testing.assert_array_equal(a.scale, b.scale)
        assert not np.allclose(a.label_scale, 1.0)


def test_similarity_refuses_a_robot_without_descriptor() -> None:
    src, tgt = scaler_inputs()
    bare = ScalerInput("folder-robot", tgt.feature_names, tgt.recordings, None)
    with pytest.raises(DadynError, match=r"robot .folder-robot. has no descriptor.*similarity"):
        SimilarityScaler().fit(src, bare)


def test_similarity_refuses_a_recording_with_zero_frequency() -> None:
    src, tgt = scaler_inputs()
    recs = dict(tgt.recordings)
    x = recs["train-001"].copy()
    x[:, tgt.index("fin_freq")] = 0.0
    recs["train-001"] = x
    still = ScalerInput("microcat", tgt.feature_names, recs, tgt.descriptor)
    with pytest.raises(
        DadynError, match="robot 'microcat': recording 'train-001' has fin frequency 0 throughout"
    ):
        SimilarityScaler().fit(src, still)


def test_similarity_refuses_an_unknown_feature() -> None:
    src, _ = scaler_inputs()
    names = (*src.feature_names[:-1], "thruster_rpm")
    odd = ScalerInput("r", names, src.recordings, src.descriptor)
    with pytest.raises(DadynError, match="no physical scale for feature 'thruster_rpm'"):
        SimilarityScaler().fit(odd, odd)
