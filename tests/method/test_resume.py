"""Resumable training: a run interrupted after epoch k and resumed from its checkpoints ends
with exactly the weights, predictions and table of an uninterrupted run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from typer.testing import CliRunner

import dadyn.train
from dadyn.checkpoint import (
    CHECKPOINT_DIR,
    RUN_FILE,
    Checkpointer,
    CheckpointError,
    CheckpointWarning,
    check_resumable,
    first_difference,
)
from dadyn.cli import app
from dadyn.experiment import (
    AE_SOURCE_HEAD,
    AUTOENCODER,
    FINE_TUNED,
    JOINT_SUPERVISED,
    Component,
    ExperimentConfig,
    ProbeRow,
    Results,
    run_experiment,
)
from dadyn.integrity import COMPLETE_FILE
from dadyn.models.baseline import Regressor
from dadyn.registry import registry
from dadyn.train import EarlyStopping, FineTune, TrainConfig, train_regressor
from tests.method.toy import toy_cli_args

runner = CliRunner()


class Events:
    """A reporter that records every event and raises KeyboardInterrupt at the ``at``-th
    ``advance`` of stage ``stop`` (after that epoch's checkpoint is written)."""

    def __init__(self, stop: str | None = None, at: int = 0) -> None:
        self.stop, self.at = stop, at
        self.log: list[tuple[str, str, object]] = []

    def start(self, stage: str, total: int) -> None:
        self.log.append(("start", stage, total))

    def advance(self, stage: str, metrics: dict[str, float] | None = None) -> None:
        self.log.append(("advance", stage, dict(metrics or {})))
        if stage == self.stop and sum(e[:2] == ("advance", stage) for e in self.log) == self.at:
            raise KeyboardInterrupt

    def end(self, stage: str) -> None:
        self.log.append(("end", stage, None))


@pytest.fixture
def trained_epochs(monkeypatch) -> list[tuple[str, int]]:
    """The (stage, epoch) pairs that are trained, seen through the loss check each step
    runs."""
    seen: list[tuple[str, int]] = []
    check = dadyn.train._check

    def counting(name: str, value: torch.Tensor, stage: str, epoch: int, step: int) -> None:
        if (stage, epoch) not in seen:
            seen.append((stage, epoch))
        check(name, value, stage, epoch, step)

    monkeypatch.setattr(dadyn.train, "_check", counting)
    return seen


def _assert_same(got: Results, want: Results) -> None:
    pd.testing.assert_frame_equal(got.table, want.table, check_exact=True)
    pd.testing.assert_frame_equal(got.per_recording, want.per_recording, check_exact=True)
    assert got.predictions.keys() == want.predictions.keys()
    for row, recs in want.predictions.items():
        assert recs.keys() == got.predictions[row].keys()
        for rid, arr in recs.items():
            assert np.array_equal(got.predictions[row][rid], arr, equal_nan=True), (row, rid)
    assert got.weights.keys() == want.weights.keys()
    for name, state in want.weights.items():
        assert state.keys() == got.weights[name].keys()
        for key, tensor in state.items():
            assert torch.equal(got.weights[name][key], tensor), (name, key)
    assert {k: h.losses for k, h in got.histories.items()} == {
        k: h.losses for k, h in want.histories.items()
    }
    assert got.diagnostics == want.diagnostics
    for key, arr in want.embeddings.items():
        assert np.array_equal(got.embeddings[key], arr), key


# -- the library: run_experiment(checkpoint_dir=...) -------------------------------------

ALL = ExperimentConfig(train=TrainConfig(epochs=2, batch_size=128), rows="all")


@pytest.fixture(scope="module")
def uninterrupted(toy_data) -> tuple[Results, list[tuple[str, str, object]]]:
    """The rows="all" run without checkpoints, and its reporter's events."""
    events = Events()
    return run_experiment(ALL, data=toy_data, reporter=events), events.log


@pytest.mark.slow
@pytest.mark.parametrize(
    "stage",
    [AUTOENCODER, JOINT_SUPERVISED, FINE_TUNED],
    ids=["autoencoder", "baseline", "fine-tune"],
)
def test_a_resumed_run_ends_as_an_uninterrupted_one(
    toy_data, uninterrupted, trained_epochs, tmp_path: Path, stage: str
) -> None:
    """Interrupted after epoch 1 of 2 of ``stage``, the run resumes there: the stages before
    are loaded (not trained again), ``stage`` trains its second epoch only, and the results
    are identical to the run without checkpoints, reporter events included."""
    folder = tmp_path / CHECKPOINT_DIR
    with pytest.raises(KeyboardInterrupt):
        run_experiment(ALL, data=toy_data, reporter=Events(stage, 1), checkpoint_dir=folder)
    before = list(trained_epochs)
    assert before[-1] == (stage, 0)
    trained_epochs.clear()
    events = Events()
    resumed = run_experiment(ALL, data=toy_data, reporter=events, checkpoint_dir=folder)
    want, want_events = uninterrupted
    _assert_same(resumed, want)
    assert events.log == want_events
    assert trained_epochs[0] == (stage, 1)
    assert before + trained_epochs == _epochs(want_events)


def _epochs(log: list[tuple[str, str, object]]) -> list[tuple[str, int]]:
    """The (stage, epoch) pairs the events advance through, in order."""
    out: list[tuple[str, int]] = []
    for kind, stage, _ in log:
        if kind == "advance":
            out.append((stage, sum(s == stage for s, _ in out)))
    return out


@pytest.mark.slow
def test_an_aligner_with_weights_resumes_with_them(toy_data, tmp_path: Path) -> None:
    """DANN's discriminator (parameters, optimiser group at lr × lr_scale) resumes exactly."""
    cfg = ALL.model_copy(update={"aligner": Component(name="dann"), "rows": "paper"})
    rows = [ProbeRow(AE_SOURCE_HEAD, ("source",))]
    want = run_experiment(cfg, data=toy_data, rows=rows)
    folder = tmp_path / CHECKPOINT_DIR
    with pytest.raises(KeyboardInterrupt):
        run_experiment(cfg, data=toy_data, rows=rows, reporter=Events(AUTOENCODER, 1),
                       checkpoint_dir=folder)  # fmt: skip
    _assert_same(run_experiment(cfg, data=toy_data, rows=rows, checkpoint_dir=folder), want)
    assert any(k.startswith("discriminator.") for k in want.weights["aligner"])


# -- the training loops -------------------------------------------------------------------


def _regressor(data) -> Regressor:
    torch.manual_seed(0)
    enc = registry("encoders").create(
        "cnn", {"dense": False}, n_features=data.n_features, window=50
    )
    return Regressor(enc)


def _fine_tune(toy_data, checkpointer: Checkpointer | None, reporter: Events):
    train = toy_data.target.splits["train"].subset(torch.arange(200))
    model = _regressor(toy_data)
    history, _ = train_regressor(
        model,
        [train],
        TrainConfig(epochs=40, batch_size=32, lr=1e-3),
        seed=0,
        reporter=reporter,
        stage="tune",
        tune=FineTune(early_stopping=EarlyStopping([toy_data.target.splits["val"]], 2)),
        checkpoint=None if checkpointer is None else checkpointer.stage("tune"),
    )
    return model, history


@pytest.mark.parametrize("at", ["first", "stop"])
def test_early_stopping_resumes_with_its_best_epoch(
    toy_data, trained_epochs, tmp_path: Path, at: str
) -> None:
    """Interrupted after the first epoch, or after the epoch that stops training (before the
    final checkpoint), a fine-tune with early stopping resumes to the same best weights and
    trains no epoch twice; then, finished, it is loaded and not trained at all."""
    want_model, want = _fine_tune(toy_data, None, Events())
    n = len(want.losses["mse"])
    assert 3 < n < 40
    ckpt = Checkpointer.open(tmp_path, {"run": 1})
    with pytest.raises(KeyboardInterrupt):
        _fine_tune(toy_data, ckpt, Events("tune", 1 if at == "first" else n))
    trained_epochs.clear()
    for expected in ([] if at == "stop" else list(range(1, n)), []):
        model, history = _fine_tune(toy_data, Checkpointer.open(tmp_path, {"run": 1}), Events())
        assert [e for _, e in trained_epochs] == expected
        assert history.losses == want.losses
        for key, tensor in want_model.state_dict().items():
            assert torch.equal(model.state_dict()[key], tensor), key
        trained_epochs.clear()


def test_checkpoints_of_another_run_are_removed_with_a_warning(tmp_path: Path) -> None:
    Checkpointer.open(tmp_path, {"config": {"seed": 0, "train": {"epochs": 2}}})
    (tmp_path / "autoencoder.pt").write_bytes(b"old")
    with pytest.warns(CheckpointWarning, match=r"config\.train\.epochs differs"):
        Checkpointer.open(tmp_path, {"config": {"seed": 0, "train": {"epochs": 3}}})
    assert sorted(p.name for p in tmp_path.iterdir()) == [RUN_FILE]
    saved = json.loads((tmp_path / RUN_FILE).read_text())
    assert saved["config"]["train"]["epochs"] == 3
    (tmp_path / "autoencoder.pt").write_bytes(b"kept")
    Checkpointer.open(tmp_path, {"config": {"seed": 0, "train": {"epochs": 3}}})
    assert (tmp_path / "autoencoder.pt").read_bytes() == b"kept"
    (tmp_path / RUN_FILE).write_text("{half")
    with pytest.warns(CheckpointWarning, match=rf"\({RUN_FILE} cannot be read\) removed"):
        Checkpointer.open(tmp_path, {"config": {"seed": 0}})
    assert sorted(p.name for p in tmp_path.iterdir()) == [RUN_FILE]


def test_a_damaged_or_foreign_checkpoint_is_one_line(tmp_path: Path) -> None:
    ckpt = Checkpointer.open(tmp_path, {"run": 1})
    model = torch.nn.Linear(2, 1)
    opt, gen = torch.optim.Adam(model.parameters()), torch.Generator()
    (tmp_path / "autoencoder.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError) as err:
        ckpt.stage("autoencoder").begin({"model": model}, opt, gen)
    assert str(err.value) == (
        f"{tmp_path / 'autoencoder.pt'}: the checkpoint of stage 'autoencoder' cannot be read "
        "(UnpicklingError); remove it, or run without --resume to start over"
    )
    other = ckpt.stage("AE")
    other.begin({"model": model}, opt, gen)
    other.save(1, {"mse": [1.0]})
    (tmp_path / "ae.pt").rename(tmp_path / "autoencoder.pt")
    with pytest.raises(CheckpointError, match="belongs to stage 'AE'"):
        Checkpointer(tmp_path).stage("autoencoder").begin({"model": model}, opt, gen)


def test_stage_files_are_named_after_the_stage_and_never_shared(tmp_path: Path) -> None:
    ckpt = Checkpointer(tmp_path)
    assert ckpt.stage("joint supervised, target ×10").path.name == "joint-supervised-target-10.pt"
    first = ckpt.stage("source-only, fine-tuned").path
    clash = ckpt.stage("source only; fine tuned").path
    assert first.name == "source-only-fine-tuned.pt"
    assert clash != first and clash.name.startswith("source-only-fine-tuned-")
    assert ckpt.stage("source-only, fine-tuned").path == first


def test_first_difference_names_the_first_differing_key() -> None:
    here = {"seed": 0, "train": {"epochs": 2, "lr": 0.001}, "rows": "paper"}
    assert first_difference(here, json.loads(json.dumps(here))) is None
    assert first_difference(here, {**here, "train": {"epochs": 3, "lr": 0.01}}) == "train.epochs"
    assert first_difference(here, {k: v for k, v in here.items() if k != "rows"}) == "rows"
    assert first_difference({"a": 1}, {"a": 1, "b": 2}) == "b"
    assert first_difference({"s": float("nan")}, {"s": float("nan")}) is None
    assert first_difference({"s": float("nan")}, {"s": 1.0}) == "s"


def test_resuming_another_config_names_the_key(tmp_path: Path) -> None:
    Checkpointer.open(tmp_path, {"config": {"seed": 0, "train": {"epochs": 3}}, "data": {}})
    with pytest.raises(CheckpointError) as err:
        check_resumable(tmp_path, {"seed": 0, "train": {"epochs": 2}})
    assert str(err.value) == (
        "the config differs from the checkpointed run's at train.epochs (2 here, 3 in "
        f"{tmp_path / RUN_FILE}); resume with the same options, or run without --resume to "
        "start over"
    )
    with pytest.raises(CheckpointError, match="has no checkpoints to resume from"):
        check_resumable(tmp_path / "none", {"seed": 0})


# -- dadyn run --resume -------------------------------------------------------------------


def _args(data_dirs, out: Path, *extra: str) -> list[str]:
    return ["run", *toy_cli_args(data_dirs, out), "--epochs", "2", *extra]


def test_resume_refusals_are_one_line(data_dirs, tmp_path: Path) -> None:
    out = tmp_path / "run"
    res = runner.invoke(app, _args(data_dirs, out, "--resume"))
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        f"error: {out} has no checkpoints to resume from (no "
        f"{out / CHECKPOINT_DIR / RUN_FILE}); run without --resume to start the run"
    )
    res = runner.invoke(app, _args(data_dirs, out, "--resume", "--force"))
    assert res.stderr.strip() == (
        "error: --resume continues an unfinished run and --force starts one over; give one of them"
    )
    out.mkdir(exist_ok=True)
    (out / COMPLETE_FILE).write_text("{}\n")
    res = runner.invoke(app, _args(data_dirs, out, "--resume"))
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        f"error: {out} holds a complete run: nothing to resume; pass --force without "
        "--resume to overwrite it"
    )


def _interrupt_at(monkeypatch, stage: str, epoch: int) -> None:
    """Ctrl-C at the first step of ``stage``'s ``epoch`` (0-based), mid-training."""
    check = dadyn.train._check

    def interrupting(name: str, value: torch.Tensor, at: str, e: int, step: int) -> None:
        if (at, e) == (stage, epoch):
            raise KeyboardInterrupt
        check(name, value, at, e, step)

    monkeypatch.setattr(dadyn.train, "_check", interrupting)


def _run_files(out: Path) -> dict[str, object]:
    payload = json.loads((out / "results.json").read_text())
    payload.pop("wall_time_s")
    preds = dict(np.load(out / "predictions.npz"))
    return {"results": payload, "predictions": preds, "weights": torch.load(out / "weights.pt")}


def _assert_same_files(got: dict[str, object], want: dict[str, object]) -> None:
    assert got["results"] == want["results"]
    assert got["predictions"].keys() == want["predictions"].keys()
    for key, arr in want["predictions"].items():
        assert np.array_equal(got["predictions"][key], arr, equal_nan=True), key
    for name, state in want["weights"].items():
        for key, tensor in state.items():
            assert torch.equal(got["weights"][name][key], tensor), (name, key)


@pytest.fixture(scope="module")
def reference_run(data_dirs, tmp_path_factory) -> dict[str, object]:
    """The files of an uninterrupted ``dadyn run`` on the toy robots."""
    out = tmp_path_factory.mktemp("reference") / "run"
    res = runner.invoke(app, _args(data_dirs, out))
    assert res.exit_code == 0, res.output
    assert not (out / CHECKPOINT_DIR).exists()
    return _run_files(out)


@pytest.mark.slow
def test_run_resume_continues_an_interrupted_run(
    data_dirs, reference_run, monkeypatch, tmp_path: Path
) -> None:
    out = tmp_path / "run"
    with monkeypatch.context() as m:
        _interrupt_at(m, AUTOENCODER, 1)
        res = runner.invoke(app, _args(data_dirs, out))
    assert res.exit_code == 130
    assert res.stderr.strip() == (
        f"interrupted at epoch 2 of 2 (training {AUTOENCODER}); checkpoints of the finished "
        f"epochs kept in {out / CHECKPOINT_DIR}; the same command with --resume continues "
        "from them"
    )
    assert not (out / COMPLETE_FILE).exists()
    assert (out / CHECKPOINT_DIR / "autoencoder.pt").is_file()

    other = runner.invoke(app, _args(data_dirs, out, "--resume", "--seed", "1"))
    assert other.exit_code == 1
    assert other.stderr.strip() == (
        "error: the config differs from the checkpointed run's at seed (1 here, 0 in "
        f"{out / CHECKPOINT_DIR / RUN_FILE}); resume with the same options, or run without "
        "--resume to start over"
    )

    res = runner.invoke(app, _args(data_dirs, out, "--resume"))
    assert res.exit_code == 0, res.output
    assert (out / COMPLETE_FILE).is_file()
    assert not (out / CHECKPOINT_DIR).exists()
    _assert_same_files(_run_files(out), reference_run)


@pytest.mark.slow
def test_a_killed_run_resumes_to_the_same_files(data_dirs, reference_run, tmp_path: Path) -> None:
    """``kill -9`` of ``dadyn run`` once the autoencoder has a checkpoint: the folder has no
    completion marker, and ``--resume`` (taking over the dead process's lock) writes the
    files of the uninterrupted run (both on one torch thread, as the tests run)."""
    out = tmp_path / "run"
    args = _args(data_dirs, out)
    proc = subprocess.Popen(
        [sys.executable, "-m", "dadyn", *args], env={**os.environ, "OMP_NUM_THREADS": "1"}
    )
    ckpt = out / CHECKPOINT_DIR / "autoencoder.pt"
    deadline = time.monotonic() + 300
    while not ckpt.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not (out / COMPLETE_FILE).exists()
    res = runner.invoke(app, _args(data_dirs, out, "--resume"))
    assert res.exit_code == 0, res.output
    _assert_same_files(_run_files(out), reference_run)


def test_a_run_without_resume_starts_over(data_dirs, tmp_path: Path) -> None:
    """Checkpoints left in the folder are removed, with a warning, before training."""
    out = tmp_path / "run"
    Checkpointer.open(out / CHECKPOINT_DIR, {"config": {}})
    stale = out / CHECKPOINT_DIR / "autoencoder.pt"
    stale.write_bytes(b"stale")
    res = runner.invoke(app, _args(data_dirs, out, "--target-minutes", "0.01"))
    assert res.exit_code == 1
    assert res.stderr.splitlines()[0] == (
        f"warning: {out / CHECKPOINT_DIR}: the interrupted run's checkpoints are removed and "
        "training starts over (--resume continues from them)"
    )
    assert not stale.exists()
