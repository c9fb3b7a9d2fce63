"""A checkpoint's progress checked against its history and the stage's epochs, and fuzzed
``run.json`` files: refused or started over in one line, never a traceback or a silent resume."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from dadyn.checkpoint import (
    RUN_FILE,
    Checkpointer,
    CheckpointError,
    CheckpointWarning,
    check_resumable,
)
from dadyn.train import TrainConfig, train_regressor
from tests.data.fuzzing import FUZZ
from tests.method.conftest import toy_data, toy_recordings  # noqa: F401


def _saved(tmp_path: Path, epoch: int, history: dict[str, list[float]]) -> Path:
    """A checkpoint of stage ``tune`` (a linear model) saved after ``epoch`` epochs."""
    ckpt = Checkpointer.open(tmp_path, {"run": 1}).stage("tune")
    model = torch.nn.Linear(2, 1)
    ckpt.begin({"model": model}, torch.optim.Adam(model.parameters()), torch.Generator())
    ckpt.save(epoch, history)
    return ckpt.path


def _edit(path: Path, **fields: object) -> None:
    state = torch.load(path, weights_only=True)
    state.update(fields)
    torch.save(state, path)


def _begin(tmp_path: Path, epochs: int | None) -> object:
    model = torch.nn.Linear(2, 1)
    ckpt = Checkpointer(tmp_path).stage("tune")
    opt, gen = torch.optim.Adam(model.parameters()), torch.Generator()
    return ckpt.begin({"model": model}, opt, gen, epochs=epochs)


def test_a_consistent_checkpoint_resumes(tmp_path: Path) -> None:
    _saved(tmp_path, 2, {"mse": [0.5, 0.25]})
    resumed = _begin(tmp_path, epochs=3)
    assert resumed.epoch == 2 and resumed.history == {"mse": [0.5, 0.25]}


@pytest.mark.parametrize(
    ("fields", "why"),
    [
        ({"epoch": 500}, "says 500 epochs are done, past the 3 the stage is configured to train"),
        ({"epoch": 1}, "says 1 epochs are done, its history holds 2 (of 'mse')"),
        ({"history": {"mse": [0.5]}}, "says 2 epochs are done, its history holds 1 (of 'mse')"),
        ({"epoch": -1}, "holds epoch -1, not a count of epochs"),
        ({"epoch": 2.5}, "holds epoch 2.5, not a count of epochs"),
        ({"history": [0.5, 0.25]}, "holds no per-epoch history"),
    ],
)
def test_an_edited_epoch_or_history_is_refused_naming_the_file(
    tmp_path: Path, fields: dict[str, object], why: str
) -> None:
    path = _saved(tmp_path, 2, {"mse": [0.5, 0.25]})
    _edit(path, **fields)
    with pytest.raises(CheckpointError) as err:
        _begin(tmp_path, epochs=3)
    assert str(err.value) == (
        f"{path}: the checkpoint of stage 'tune' {why}; remove it, or run without --resume to "
        "start over"
    )


def test_training_refuses_a_checkpoint_past_its_epochs(toy_data, tmp_path: Path) -> None:  # noqa: F811
    """The hostile trial's case: a checkpoint whose epoch was set past the run's epochs
    resumed into a "complete" run that had trained a fraction of them."""
    train = toy_data.target.splits["train"].subset(torch.arange(64))
    config = TrainConfig(epochs=2, batch_size=32)

    def tune(ckpt: Checkpointer) -> None:
        torch.manual_seed(0)
        from dadyn.models.baseline import Regressor
        from dadyn.registry import registry

        enc = registry("encoders").create(
            "cnn", {"dense": False}, n_features=toy_data.n_features, window=50
        )
        train_regressor(Regressor(enc), [train], config, seed=0, checkpoint=ckpt.stage("tune"))

    tune(Checkpointer.open(tmp_path, {"run": 1}))
    _edit(tmp_path / "tune.pt", epoch=400, finished=True)
    with pytest.raises(CheckpointError, match="says 400 epochs are done, past the 2 the stage"):
        tune(Checkpointer.open(tmp_path, {"run": 1}))


_json = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner),
    max_leaves=12,
)


@FUZZ
@given(
    text=st.one_of(
        _json.map(json.dumps),
        st.builds(
            lambda cfg: json.dumps({"config": cfg}),
            st.dictionaries(st.sampled_from(["seed", "train", "rows"]), _json, max_size=3),
        ),
        st.text(max_size=40),
        st.binary(max_size=40).map(lambda b: b.decode("latin-1")),
    )
)
def test_fuzzed_run_json_is_refused_or_started_over_in_one_line(
    tmp_path_factory: pytest.TempPathFactory, text: str
) -> None:
    folder = tmp_path_factory.mktemp("ckpt")
    (folder / RUN_FILE).write_text(text, encoding="utf-8")
    config = {"seed": 0, "train": {"epochs": 2}}
    try:
        check_resumable(folder, config)
    except CheckpointError as exc:
        message = str(exc)
        assert "\n" not in message and str(folder / RUN_FILE) in message, message
    else:
        assert json.loads(text)["config"] == config
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        Checkpointer.open(folder, {"config": config})
    assert all(issubclass(w.category, CheckpointWarning) for w in seen)
    assert json.loads((folder / RUN_FILE).read_text()) == {"config": config}
