"""`dadyn run` end to end on a tiny dataset, and its config errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dadyn import registry as reg
from dadyn.cli import app
from dadyn.experiment import MODELS
from tests.method.toy import toy_cli_args

runner = CliRunner()


def _args(data_dirs, out: Path, *extra: str) -> list[str]:
    return ["run", *toy_cli_args(data_dirs, out), "--aligner", "mmd", *extra]


@pytest.mark.slow
def test_run_writes_the_run_folder(data_dirs, tmp_path: Path) -> None:
    out = tmp_path / "run"
    res = runner.invoke(app, _args(data_dirs, out), env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    for model in MODELS:
        assert model in res.stdout
    for f in (
        "results.json",
        "results.csv",
        "results.md",
        "weights.pt",
        "manifest.json",
        "embeddings.npz",
        "predictions.npz",
    ):
        assert (out / f).is_file()
    payload = json.loads((out / "results.json").read_text())
    assert [m["model"] for m in payload["models"]] == list(MODELS)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["config"]["train"]["epochs"] == 1
    assert manifest["config"]["aligner"]["params"]["bandwidth"] == "median"
    assert manifest["seed"] == 0
    assert "torch" in manifest["versions"]

    again = runner.invoke(app, _args(data_dirs, out))
    assert again.exit_code == 1
    assert again.stderr.strip() == (
        f"error: {out} already holds the results of this configuration; --out NEW_FOLDER "
        "keeps them and writes elsewhere, --force retrains and overwrites them"
    )


def test_bad_plugin_params_are_located(data_dirs, tmp_path: Path) -> None:
    res = runner.invoke(
        app,
        _args(data_dirs, tmp_path / "r", "-o", "aligner.params.sigma=-1", "-o", "probe.params.x=1"),
    )
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        "error: invalid experiment config:\n"
        "  aligner.params.sigma: Input should be greater than 0 (got -1)\n"
        "  probe.params.x: Extra inputs are not permitted (got 1)"
    )


def test_unknown_aligner(data_dirs, tmp_path: Path) -> None:
    res = runner.invoke(app, [*_args(data_dirs, tmp_path / "r"), "--aligner", "mdd"])
    assert res.exit_code == 1
    installed = ", ".join(reg.aligners.names())
    assert res.stderr.strip() == (
        f"error: unknown aligners plugin 'mdd'; installed: {installed}. Did you mean 'mmd'?"
    )


def test_config_file_and_bad_keys(data_dirs, tmp_path: Path) -> None:
    cfg = tmp_path / "exp.toml"
    cfg.write_text("[train]\nepochs = 1\nlamda_dyn = 0.0\n")
    res = runner.invoke(app, [*_args(data_dirs, tmp_path / "r"), "--config", str(cfg)])
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        "error: invalid experiment config: "
        "train.lamda_dyn: Extra inputs are not permitted (did you mean 'lambda_dyn'?)"
    )
    bad = tmp_path / "exp.yaml"
    bad.write_text("train: [1, 2\n")
    res = runner.invoke(app, [*_args(data_dirs, tmp_path / "r"), "--config", str(bad)])
    assert res.exit_code == 1
    assert res.stderr.startswith(f"error: {bad}: not valid YAML:")


@pytest.mark.slow
def test_the_label_budget_flags_reach_the_run_folder(data_dirs, tmp_path: Path) -> None:
    out = tmp_path / "run"
    extra = ("--target-minutes", "0.3", "--target-val-minutes", "0.2", "--rows", "paper")
    res = runner.invoke(app, _args(data_dirs, out, *extra), env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    budget = json.loads((out / "results.json").read_text())["dataset"]["label_budget"]
    assert budget["train"]["requested_minutes"] == 0.3
    assert budget["train"]["labelled_minutes"] == pytest.approx(0.3)
    assert budget["val"]["labelled_minutes"] == pytest.approx(0.2)
    (seg,) = budget["train"]["segments"]
    assert seg["recording"].startswith("train-") and seg["samples"] == 900
    assert seg["end_s"] - seg["start_s"] == pytest.approx(899 / 50)


def test_a_budget_shorter_than_a_window_is_one_error_line(data_dirs, tmp_path: Path) -> None:
    res = runner.invoke(app, _args(data_dirs, tmp_path / "r", "--target-minutes", "0.01"))
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        "error: microcat train: a label budget of 0.01 min is 30 samples, shorter than one "
        "window (50 samples, 1.00 s); give at least that, or 0"
    )


def test_unknown_scaler_is_named(data_dirs, tmp_path: Path) -> None:
    res = runner.invoke(app, [*_args(data_dirs, tmp_path / "r"), "--scaler", "zscor"])
    assert res.exit_code == 1
    installed = ", ".join(reg.scalers.names())
    assert res.stderr.strip() == (
        f"error: unknown scalers plugin 'zscor'; installed: {installed}. Did you mean 'zscore'?"
    )


def test_the_old_scaling_keys_point_to_the_scaler(data_dirs, tmp_path: Path) -> None:
    res = runner.invoke(app, [*_args(data_dirs, tmp_path / "r"), "-o", "label_scale=fin-tip"])
    assert res.exit_code == 1
    assert "'scaling' and 'label_scale' were replaced by the scaler component" in res.stderr
    assert "similarity with scaler.params.standardise=per-robot" in res.stderr


@pytest.mark.slow
def test_a_similarity_run_names_its_scaler(data_dirs, tmp_path: Path) -> None:
    out = tmp_path / "run"
    res = runner.invoke(app, _args(data_dirs, out, "--scaler", "similarity"))
    assert res.exit_code == 0, res.output
    saved = json.loads((out / "results.json").read_text())["dataset"]["scaling"]
    assert saved["scaler"] == {
        "name": "similarity",
        "params": {
            "rate": "frequency",
            "acceleration": "fin",
            "standardise": "source",
            "water_density": 1000.0,
        },
    }
    assert saved["target"]["stats"]["u_ref"] > 0
    report = (out / "report.md").read_text()
    assert "scaler similarity" in report
    assert "| target label scale (vx, vy, wz) |" in report
