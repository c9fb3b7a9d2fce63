"""One config path for ``dadyn run`` and ``dadyn compare``: defaults, file, flags, overrides."""

from __future__ import annotations

import pickle
import re
from pathlib import Path

import pytest

from dadyn.config_file import ConfigFileError, experiment_config, experiment_config_data
from dadyn.errors import DadynError
from dadyn.experiment import ExperimentConfig
from dadyn.registry import PluginConfigError, registry


def test_file_then_flags_then_overrides_lay_over_the_defaults(tmp_path: Path) -> None:
    file = tmp_path / "exp.toml"
    file.write_text('seed = 5\n[train]\nepochs = 7\n[aligner]\nname = "coral"\n')
    flags = {"train.epochs": 3, "seed": None, "encoder.name": "gru"}
    data = experiment_config_data(file, flags, ["train.lambda_dyn=0.25"])
    defaults = ExperimentConfig().model_dump(mode="json")
    assert data["seed"] == 5
    assert data["train"]["epochs"] == 3
    assert data["train"]["lambda_dyn"] == 0.25
    assert data["aligner"]["name"] == "coral"
    assert data["encoder"]["name"] == "gru"
    assert data["window"] == defaults["window"]
    assert experiment_config_data(file, flags, ["train.epochs=2"])["train"]["epochs"] == 2
    assert experiment_config_data(None, {}) == defaults


def test_the_config_is_validated_and_resolved_once() -> None:
    cfg = experiment_config(None, {"aligner.name": "mmd", "train.epochs": 4}, [])
    assert cfg.train.epochs == 4
    assert cfg.aligner.params == registry("aligners").validate_params("mmd", {}).model_dump(
        mode="json"
    )
    assert cfg.aligner.params["bandwidth"] == "median"


def test_bad_configs_are_located() -> None:
    with pytest.raises(ConfigFileError) as info:
        experiment_config(None, {"train.epochs": None}, ["train.lamda_dyn=0", "seed=x"])
    assert str(info.value) == (
        "invalid experiment config:\n"
        "  train.lamda_dyn: Extra inputs are not permitted (did you mean 'lambda_dyn'?)\n"
        "  seed: Input should be a valid integer, unable to parse string as an integer "
        "(got 'x')"
    )
    assert isinstance(info.value, DadynError)
    assert str(pickle.loads(pickle.dumps(info.value))) == str(info.value)
    with pytest.raises(PluginConfigError) as plugin:
        experiment_config(None, {}, ["aligner.params.sigma=-1"])
    assert str(plugin.value) == (
        "invalid experiment config: aligner.params.sigma: Input should be greater than 0 (got -1)"
    )
    with pytest.raises(
        ConfigFileError, match=re.escape("override 'train.epochs' is not of the form key=value")
    ):
        experiment_config_data(None, {}, ["train.epochs"])


@pytest.mark.parametrize(
    ("override", "line"),
    [
        ("trian.epochs=3", "trian: Extra inputs are not permitted (did you mean 'train'?)"),
        ("train.epohcs=3", "train.epohcs: Extra inputs are not permitted (did you mean 'epochs'?)"),
        ("windw.stride=3", "windw: Extra inputs are not permitted (did you mean 'window'?)"),
        ("train.zzz=3", "train.zzz: Extra inputs are not permitted (got 3)"),
        (
            "aligner.params.bandwith=1",
            "aligner.params.bandwith: Extra inputs are not permitted (did you mean 'bandwidth'?)",
        ),
        ("seed=-1", "seed: Input should be greater than or equal to 0 (got -1)"),
        (
            "target.params.seed=-1",
            "target.params.seed: Input should be greater than or equal to 0 (got -1)",
        ),
    ],
)
def test_unknown_keys_get_a_close_match_and_bad_seeds_their_key(override: str, line: str) -> None:
    with pytest.raises(DadynError) as info:
        experiment_config(None, {}, [override])
    assert str(info.value) == f"invalid experiment config: {line}"


def test_another_plugin_starts_from_its_own_parameters(tmp_path: Path) -> None:
    gru = registry("encoders").load("gru").Config().model_dump(mode="json")
    cfg = experiment_config(None, {"baseline_encoder.name": "gru"})
    assert cfg.baseline_encoder.params == gru
    file = tmp_path / "exp.toml"
    file.write_text('[baseline_encoder]\nname = "gru"\n')
    assert experiment_config(file, {}).baseline_encoder.params == gru
    assert (
        experiment_config(None, {"baseline_encoder.name": "cnn"}).baseline_encoder.params["dense"]
        is False
    )
    with pytest.raises(PluginConfigError, match=r"baseline_encoder\.params\.dense"):
        experiment_config(
            None, {"baseline_encoder.name": "gru"}, ["baseline_encoder.params.dense=false"]
        )


def test_cache_dir_goes_to_each_simulated_robot_unless_set(tmp_path: Path) -> None:
    data = experiment_config_data(
        None, {}, [f"target.params.cache_dir={tmp_path / 'own'}"], cache_dir=tmp_path
    )
    assert data["source"]["params"]["cache_dir"] == str(tmp_path)
    assert data["target"]["params"]["cache_dir"] == str(tmp_path / "own")
    folder = {"source.name": str(tmp_path / "not-a-plugin")}
    assert (
        "cache_dir"
        not in experiment_config_data(None, folder, cache_dir=tmp_path)["source"]["params"]
    )
    cfg = experiment_config(None, {}, cache_dir=tmp_path)
    assert Path(cfg.source.params["cache_dir"]) == tmp_path
