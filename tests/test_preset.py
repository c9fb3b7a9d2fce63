"""Presets: named complete configurations under the flags, ``--print-config`` and the
conformance check."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.config_file import experiment_config
from dadyn.experiment import ExperimentConfig, resolve_config
from dadyn.preset import Preset
from dadyn.registry import registry
from dadyn.testing import check_preset

runner = CliRunner()


@pytest.mark.parametrize("name", ["paper", "recommended"])
def test_the_built_in_presets_meet_the_contract(name: str) -> None:
    check_preset(registry("presets").load(name))


def test_the_paper_preset_is_the_default() -> None:
    assert experiment_config(None, {}, preset="paper") == resolve_config(ExperimentConfig())


def test_flags_and_overrides_apply_over_the_preset() -> None:
    recommended = experiment_config(None, {}, preset="recommended")
    assert recommended.scaler.name == "similarity"
    assert recommended.scaler.params["standardise"] == "per-robot"
    assert recommended.head.wz_from == "gyro-residual"
    assert recommended.source.params["labels"] == recommended.target.params["labels"] == "fused"
    assert recommended.encoder.params["last_sample"] is True
    assert recommended.baseline_encoder.params["last_sample"] is True
    zscore = experiment_config(None, {"scaler.name": "zscore"}, preset="recommended")
    assert zscore.scaler.name == "zscore" and zscore.scaler.params == {}
    assert zscore.head.wz_from == "gyro-residual"
    model = experiment_config(None, {}, ["head.wz_from=model"], preset="recommended")
    assert model.head.wz_from == "model" and model.scaler.name == "similarity"
    folder = experiment_config(None, {"source.name": "twin:microcat"}, preset="recommended")
    assert "labels" not in folder.source.params or folder.source.params["labels"] == "poses"
    assert folder.target.params["labels"] == "fused"


def test_print_config_reads_back_through_config(tmp_path: Path) -> None:
    printed = runner.invoke(app, ["run", "--preset", "recommended", "--print-config"])
    assert printed.exit_code == 0, printed.output
    file = tmp_path / "recommended.yaml"
    file.write_text(printed.stdout)
    again = runner.invoke(app, ["run", "--config", str(file), "--print-config"])
    assert again.exit_code == 0, again.output
    assert yaml.safe_load(again.stdout) == yaml.safe_load(printed.stdout)
    assert yaml.safe_load(printed.stdout)["scaler"]["name"] == "similarity"


def test_an_unknown_preset_is_one_line() -> None:
    res = runner.invoke(app, ["run", "--preset", "recomended", "--print-config"])
    assert res.exit_code == 1
    assert res.stderr.startswith("error: unknown presets plugin 'recomended'")
    assert len(res.stderr.strip().splitlines()) == 1


def test_compare_takes_one_experiment_and_one_grid_preset() -> None:
    res = runner.invoke(
        app, ["compare", "--preset", "recommended", "--preset", "lambda-sweep", "--print-config"]
    )
    assert res.exit_code == 0, res.output
    assert yaml.safe_load(res.stdout)["scaler"]["name"] == "similarity"
    res = runner.invoke(
        app, ["compare", "--preset", "recommended", "--preset", "paper", "--print-config"]
    )
    assert res.exit_code == 1
    assert "recommended and paper are both experiment presets" in res.stderr


def test_a_preset_that_names_a_missing_plugin_fails_its_check() -> None:
    class Broken(Preset):
        name = "broken"
        summary = "names an aligner nobody installed"

        def settings(self) -> dict[str, Any]:
            return {"aligner": {"name": "nosuch"}}

    with pytest.raises(AssertionError, match="do not make a valid experiment config"):
        check_preset(Broken)
