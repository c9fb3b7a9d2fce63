"""``similarity`` with every encoder, aligner and probe: the run trains and scores in SI."""

from __future__ import annotations

import numpy as np
import pytest

from dadyn.experiment import (
    AE_SOURCE_HEAD,
    SOURCE_ONLY,
    Component,
    ExperimentConfig,
    ProbeRow,
    SupervisedRow,
    run_experiment,
)
from dadyn.registry import registry
from dadyn.train import TrainConfig

pytestmark = pytest.mark.slow

COMBOS = [
    ("cnn", "mmd", "linear"),
    ("gru", "dann", "knn"),
    ("lstm", "coral", "mlp"),
    ("transformer", "kl", "linear"),
    ("cnn", "none", "knn"),
    ("deepvl", "mmd", "mlp"),
]


def test_every_encoder_aligner_and_probe_runs_with_similarity(similarity_data) -> None:
    assert sorted({c[0] for c in COMBOS}) == registry("encoders").names()
    assert sorted({c[1] for c in COMBOS}) == registry("aligners").names()
    assert sorted({c[2] for c in COMBOS}) == registry("probes").names()
    scale = similarity_data.target.scaling.label_scale
    rows = [
        SupervisedRow(SOURCE_ONLY, ("source",), seed_offset=3),
        ProbeRow(AE_SOURCE_HEAD, ("source",)),
    ]
    for encoder, aligner, probe in COMBOS:
        cfg = ExperimentConfig(
            encoder=Component(name=encoder),
            aligner=Component(name=aligner),
            probe=Component(name=probe),
            scaler=Component(name="similarity"),
            train=TrainConfig(epochs=1, batch_size=128),
        )
        res = run_experiment(cfg, data=similarity_data, rows=rows)
        assert list(res.table["model"]) == [SOURCE_ONLY, AE_SOURCE_HEAD]
        assert np.isfinite(res.table.drop(columns="model").to_numpy(float)).all()
        pred = np.concatenate(list(res.predictions[AE_SOURCE_HEAD].values()))
        truth = np.concatenate(
            [ws.y().numpy() for ws in similarity_data.target.splits["test"].by_recording().values()]
        )
        # predictions come back in SI: of the target's speed, not of its dimensionless labels
        assert 0.2 < pred[:, 0].std() / truth[:, 0].std() < 5.0, (encoder, aligner, probe)
        assert res.dataset_summary["scaling"]["target"]["label_scale"] == pytest.approx(
            scale.tolist()
        )
