"""The run as a loop over row specs: custom lists, the baselines' encoder, diagnostics."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import torch
from torch.nn import functional as F

from dadyn.config_file import experiment_config
from dadyn.experiment import (
    AE_JOINT_HEAD,
    AE_SOURCE_HEAD,
    AUTOENCODER,
    MODELS,
    PAPER_ROWS,
    SOURCE_ONLY,
    TARGET_ONLY,
    Component,
    ExperimentConfig,
    ProbeRow,
    Results,
    SupervisedRow,
    resolve_config,
    run_experiment,
)
from dadyn.models.baseline import Regressor
from dadyn.registry import PluginConfigError, PluginError, registry
from dadyn.train import TrainConfig

FAST = ExperimentConfig(train=TrainConfig(epochs=2, batch_size=128))


@pytest.fixture(scope="module")
def full(toy_data) -> Results:
    return run_experiment(FAST, data=toy_data)


def _row(res: Results, name: str) -> pd.DataFrame:
    return res.per_recording[res.per_recording["model"] == name].reset_index(drop=True)


def test_paper_rows_are_table_one_in_order() -> None:
    assert MODELS == (
        "target-only",
        "joint supervised",
        "source-only",
        "AE joint head",
        "AE source head",
    )
    assert tuple(r.name for r in PAPER_ROWS) == MODELS


def test_a_custom_list_runs_just_its_rows_with_the_same_numbers(toy_data, full) -> None:
    """A supervised row alone trains no autoencoder and scores as in the full run."""
    rows = [r for r in PAPER_ROWS if r.name == SOURCE_ONLY]
    res = run_experiment(FAST, data=toy_data, rows=rows)
    assert list(res.table["model"]) == [SOURCE_ONLY]
    pd.testing.assert_frame_equal(_row(res, SOURCE_ONLY), _row(full, SOURCE_ONLY))
    assert AUTOENCODER not in res.histories and AUTOENCODER not in res.weights
    assert "latents_source" not in res.embeddings and "inputs_source" in res.embeddings
    assert res.diagnostics == {}


def test_a_probe_row_alone_trains_the_same_autoencoder(toy_data, full) -> None:
    res = run_experiment(FAST, data=toy_data, rows=[ProbeRow(AE_SOURCE_HEAD, ("source",))])
    assert list(res.table["model"]) == [AE_SOURCE_HEAD]
    pd.testing.assert_frame_equal(_row(res, AE_SOURCE_HEAD), _row(full, AE_SOURCE_HEAD))
    assert res.diagnostics == {AE_SOURCE_HEAD: full.diagnostics[AE_SOURCE_HEAD]}
    np.testing.assert_array_equal(
        res.embeddings["latents_target"], full.embeddings["latents_target"]
    )


def test_probe_rows_report_the_chosen_alpha(full) -> None:
    grid = registry("probes").load("linear").Config().alphas
    assert set(full.diagnostics) == {AE_JOINT_HEAD, AE_SOURCE_HEAD}
    for stats in full.diagnostics.values():
        assert set(stats) == {"alpha"} and stats["alpha"] in grid


def test_rows_appear_in_the_order_given(toy_data) -> None:
    rows = [
        SupervisedRow(SOURCE_ONLY, ("source",), seed_offset=3),
        SupervisedRow("mine", ("target",)),
    ]
    res = run_experiment(FAST, data=toy_data, rows=rows)
    assert list(res.table["model"]) == [SOURCE_ONLY, "mine"]
    assert list(res.per_recording["model"]) == [SOURCE_ONLY] * 2 + ["mine"] * 2
    assert list(res.predictions) == [SOURCE_ONLY, "mine"]


def test_seed_offset_fixes_a_supervised_row(toy_data, full) -> None:
    """The same spec under another name scores as the paper's target-only row."""
    res = run_experiment(
        FAST, data=toy_data, rows=[SupervisedRow("again", ("target",), seed_offset=1)]
    )
    want = _row(full, TARGET_ONLY).assign(model="again")
    pd.testing.assert_frame_equal(_row(res, "again"), want)


@pytest.mark.parametrize("trains_on", [(), ("robot",), ("source", "sauce"), ("target", "target")])
def test_a_row_must_train_on_known_robots(trains_on) -> None:
    with pytest.raises(ValueError, match="trains_on must name 'source' and/or 'target'"):
        SupervisedRow("bad", trains_on)


def test_row_names_must_be_unique(toy_data) -> None:
    rows = [SupervisedRow("x", ("target",)), ProbeRow("x", ("source",))]
    with pytest.raises(ValueError, match="given twice: x"):
        run_experiment(FAST, data=toy_data, rows=rows)
    with pytest.raises(ValueError, match="at least one row spec"):
        run_experiment(FAST, data=toy_data, rows=[])


def test_default_baseline_is_the_papers_regressor(toy_data) -> None:
    """Conv1d, max-pool, ReLU and one linear layer, against a direct computation."""
    cfg = resolve_config(ExperimentConfig())
    assert cfg.baseline_encoder.name == "cnn" and cfg.baseline_encoder.params["dense"] is False
    enc = registry("encoders").create(
        "cnn", cfg.baseline_encoder.params, n_features=toy_data.n_features, window=50
    )
    model = Regressor(enc)
    assert [tuple(p.shape) for p in model.parameters()] == [
        (32, toy_data.n_features, 5),
        (32,),
        (3, 32 * 25),
        (3,),
    ]
    x = toy_data.target.splits["test"].x(torch.arange(8))
    conv = model.encoder.conv
    h = F.conv1d(x.transpose(1, 2), conv.weight, conv.bias, padding=2)
    want = F.relu(F.max_pool1d(h, 2)).flatten(1) @ model.out.weight.T + model.out.bias
    torch.testing.assert_close(model(x), want)


def test_a_gru_baseline_trains_and_is_scored(toy_data, full) -> None:
    cfg = ExperimentConfig(train=FAST.train, baseline_encoder={"name": "gru"})
    rows = [r for r in PAPER_ROWS if r.name == TARGET_ONLY]
    res = run_experiment(cfg, data=toy_data, rows=rows)
    assert res.config.baseline_encoder.name == "gru"
    assert any(k.startswith("encoder.rnn.") for k in res.weights[TARGET_ONLY])
    got = _row(res, TARGET_ONLY)
    assert np.isfinite(got.filter(like="rmse_").to_numpy()).all()
    assert not got.equals(_row(full, TARGET_ONLY))


def test_an_unknown_baseline_encoder_is_named() -> None:
    with pytest.raises(PluginError) as err:
        resolve_config(ExperimentConfig(baseline_encoder={"name": "gur"}))
    assert str(err.value).startswith("baseline_encoder: unknown encoders plugin 'gur'; installed: ")


def test_bad_baseline_encoder_params_are_located() -> None:
    with pytest.raises(PluginConfigError) as err:
        resolve_config(ExperimentConfig(baseline_encoder={"name": "cnn", "params": {"pool": 0}}))
    assert "baseline_encoder.params.pool" in str(err.value)


def test_resolving_twice_changes_nothing() -> None:
    once = resolve_config(ExperimentConfig(aligner={"name": "mmd", "params": {"sigma": 2.0}}))
    assert resolve_config(once) == once


@pytest.mark.parametrize("name", ["gru", "transformer"])
def test_naming_another_baseline_encoder_over_the_defaults_starts_from_its_own(name) -> None:
    """What ``--baseline-encoder NAME`` does: the flag laid over the defaults."""
    cfg = experiment_config(None, {"baseline_encoder.name": name})
    assert cfg.baseline_encoder.name == name
    want = registry("encoders").load(name).Config().model_dump(mode="json")
    assert cfg.baseline_encoder.params == want


def test_explicit_cnn_params_are_kept() -> None:
    cfg = resolve_config(
        ExperimentConfig(baseline_encoder={"name": "cnn", "params": {"dense": True}})
    )
    assert cfg.baseline_encoder.params["dense"] is True


@pytest.mark.parametrize(
    ("old", "scaler"),
    [
        ({}, {"name": "zscore", "params": {}}),
        ({"scaling": "pooled"}, {"name": "pooled", "params": {}}),
        (
            {"scaling": "per-robot", "label_scale": "fin-tip"},
            {"name": "similarity", "params": {"standardise": "per-robot"}},
        ),
    ],
)
def test_configs_of_runs_before_the_scaler_read_as_their_scaler(old, scaler) -> None:
    assert ExperimentConfig.model_validate(old).scaler.model_dump() == scaler


def test_an_old_config_with_no_scaler_equivalent_is_refused() -> None:
    with pytest.raises(ValueError, match="scaling='pooled' with label_scale='fin-tip' has no"):
        ExperimentConfig.model_validate({"scaling": "pooled", "label_scale": "fin-tip"})


def test_data_scaled_by_another_scaler_than_the_configs_is_refused(toy_data) -> None:
    cfg = ExperimentConfig(scaler=Component(name="pooled"), train=TrainConfig(epochs=1))
    with pytest.raises(ValueError, match="scaled by 'zscore' but the config names scaler 'pooled'"):
        run_experiment(cfg, data=toy_data)
