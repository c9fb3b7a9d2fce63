"""The default run-folder name: the paper's run keeps its name, every other configuration
gets its own."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dadyn.experiment import ExperimentConfig, resolve_config
from dadyn.experiment.run_name import config_differences, default_run_name


def _name(data: dict[str, Any]) -> str:
    return default_run_name(
        resolve_config(ExperimentConfig.model_validate(data)), "ucat", "microcat"
    )


def test_the_paper_run_keeps_its_name() -> None:
    assert _name({}) == "ucat-to-microcat-mmd-cnn-seed0"
    assert _name({"source": {"name": "ucat", "params": {"cache_dir": "/elsewhere"}}}) == (
        "ucat-to-microcat-mmd-cnn-seed0"
    )


@pytest.mark.parametrize(
    ("data", "name"),
    [
        ({"scaler": {"name": "similarity"}, "train": {"epochs": 2}}, "seed0-similarity-epochs2"),
        ({"target_labels": {"minutes": 1}}, "seed0-minutes1"),
        ({"train": {"lambda_dyn": 0.0}}, "seed0-lambda_dyn0"),
        ({"encoder": {"name": "cnn", "params": {"last_sample": True}}}, "seed0-last_sample"),
        ({"baseline_encoder": {"name": "gru"}}, "seed0-baseline_encoder-gru"),
        ({"rows": "paper,baselines"}, "seed0-rows-paper+baselines"),
        ({"seed": 3, "aligner": {"name": "coral"}}, "coral-cnn-seed3"),
    ],
)
def test_a_setting_off_the_paper_names_itself(data: dict[str, Any], name: str) -> None:
    assert _name(data).endswith(name)


def test_a_plugins_own_defaults_are_not_differences() -> None:
    cfg = resolve_config(ExperimentConfig.model_validate({"scaler": {"name": "similarity"}}))
    assert config_differences(cfg) == {"scaler.name": "similarity"}


def test_what_would_not_read_back_is_hashed() -> None:
    train = {"epochs": 3, "batch_size": 64, "lambda_dyn": 0.25, "lambda_align": 0.75}
    many = {"rows": "paper,baselines,few-shot", "hidden": 64, "train": train}
    long = _name({**many, "train": {**train, "lr": 0.002}})
    assert long.startswith("ucat-to-microcat-mmd-cnn-seed0-epochs3-batch_size64-lr0.002-")
    assert "rows-" not in long
    assert len(long) < 160
    digest = long.rsplit("-", 1)[-1]
    assert len(digest) == 8 and int(digest, 16) >= 0
    assert _name({**many, "train": {**train, "lr": 0.003}}) != long


@settings(max_examples=25, deadline=None)
@given(
    epochs=st.integers(1, 500),
    lr=st.floats(1e-5, 1.0, allow_nan=False),
    bump=st.floats(1e-9, 1e-3),
    lambda_dyn=st.floats(0.0, 5.0, allow_nan=False),
)
def test_different_configurations_get_different_folders(
    epochs: int, lr: float, bump: float, lambda_dyn: float
) -> None:
    a = _name({"train": {"epochs": epochs, "lr": lr, "lambda_dyn": lambda_dyn}})
    b = _name({"train": {"epochs": epochs, "lr": lr + bump, "lambda_dyn": lambda_dyn}})
    assert a != b
    assert "/" not in a and not a.startswith(".")
