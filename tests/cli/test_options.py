"""The one map from flags to config keys (:mod:`dadyn.cli.options`): every config flag is a
key of the experiment config, reaches that key on each command, and shows the config's
description and default in the help."""

from __future__ import annotations

import re

import pytest
import yaml
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.cli.options import CONFIG_FLAGS, config_field, config_flags, flag_help
from dadyn.experiment import ExperimentConfig

runner = CliRunner()

VALUES: dict[str, tuple[str, object]] = {
    "source": ("microcat", "microcat"),
    "target": ("ucat", "ucat"),
    "aligner": ("coral", "coral"),
    "encoder": ("gru", "gru"),
    "baseline_encoder": ("lstm", "lstm"),
    "probe": ("knn", "knn"),
    "scaler": ("pooled", "pooled"),
    "epochs": ("3", 3),
    "seed": ("2", 2),
    "target_minutes": ("1.5", 1.5),
    "target_val_minutes": ("0.5", 0.5),
    "rows": ("baselines", "baselines"),
}
"""For each config flag, a value other than the default: as given, and as the config holds it."""

NOT_ON = {"compare": {"aligner", "encoder", "seed"}, "curve": {"seed", "target_minutes"}}
"""The config flags a command sets per cell, so does not take."""


def _get(data: dict[str, object], key: str) -> object:
    for part in key.split("."):
        data = data[part]  # type: ignore[assignment]
    return data


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def test_every_config_flag_is_a_described_config_key_of_its_type() -> None:
    assert VALUES.keys() == CONFIG_FLAGS.keys()
    defaults = ExperimentConfig().model_dump(mode="json")
    for name, flag in CONFIG_FLAGS.items():
        description, default = config_field(flag.key)
        assert description, f"{flag.key} has no description in the config"
        assert default == _get(defaults, flag.key)
        expected = VALUES[name][1]
        assert default is None or isinstance(default, type(expected)), name
        assert expected != default


def test_a_key_that_is_not_in_the_config_is_refused() -> None:
    with pytest.raises(KeyError, match=r"'train\.epoch' is not a key of the experiment config"):
        config_field("train.epoch")
    with pytest.raises(KeyError, match=r"'seed\.x' is not a key"):
        config_field("seed.x")
    with pytest.raises(KeyError, match="not config flags: sed"):
        config_flags(exclude=("sed",))


@pytest.mark.parametrize("command", ["run", "compare", "curve"])
def test_each_config_flag_reaches_its_config_key(command: str) -> None:
    names = [n for n in CONFIG_FLAGS if n not in NOT_ON.get(command, set())]
    args = [a for n in names for a in (_flag(n), VALUES[n][0])]
    res = runner.invoke(app, [command, *args, "--print-config"])
    assert res.exit_code == 0, res.output
    printed = yaml.safe_load(res.stdout)
    for name in names:
        assert _get(printed, CONFIG_FLAGS[name].key) == VALUES[name][1], name


@pytest.mark.parametrize("command", ["run", "compare", "curve"])
def test_the_help_shows_each_flags_description_and_the_configs_default(command: str) -> None:
    res = runner.invoke(app, [command, "--help"], env={"COLUMNS": "1000"})
    assert res.exit_code == 0, res.output
    lines = {
        m.group(1): line
        for line in res.stdout.splitlines()
        if (m := re.match(r"│ (--[a-z-]+)\s", line))
    }
    for name, flag in CONFIG_FLAGS.items():
        if name in NOT_ON.get(command, set()):
            assert _flag(name) not in lines
            continue
        description, default = config_field(flag.key)
        assert description is not None
        line = lines[_flag(name)]
        assert description[1:] in line
        if command == "curve" and name == "rows":
            assert "[default: all]" in line
            assert "(default:" not in line
        else:
            assert f"(default: {default}; config key {flag.key})." in line


def test_flag_help_is_the_description_with_the_default() -> None:
    description, _ = config_field("train.epochs")
    assert flag_help("epochs") == (
        f"{description[0].upper()}{description[1:]} (default: 50; config key train.epochs)."  # type: ignore[index]
    )


def test_compare_takes_plugin_parameters_per_cell_and_the_rest_on_its_base() -> None:
    res = runner.invoke(
        app,
        ["compare", "--aligners", "mmd", "--encoders", "gru", "--print-config",
         "-o", "aligners.mmd.sigma=0.5", "-o", "encoders.gru.hidden=16",
         "-o", "probes.linear.alphas=[1, 2]", "--epochs", "3", "-o", "train.epochs=4"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    printed = yaml.safe_load(res.stdout)
    assert printed["aligner"]["params"]["sigma"] == 0.5
    assert printed["encoder"]["params"]["hidden"] == 16
    assert printed["probe"]["params"]["alphas"] == [1.0, 2.0]
    assert printed["train"]["epochs"] == 4
    assert printed["baseline_encoder"]["params"]["hidden"] != 16


@pytest.mark.parametrize(
    ("item", "flag"),
    [("aligner.name=kl", "--aligners"), ("encoder.params.hidden=3", "--encoders")],
)
def test_compare_refuses_a_key_it_sets_per_cell(item: str, flag: str) -> None:
    res = runner.invoke(app, ["compare", "--print-config", "-o", item])
    assert res.exit_code == 1
    key = item.split(".")[0]
    assert res.stderr == (
        f"error: -o {item}: compare sets {key} per cell; use {flag}, and -o "
        f"{key}s.<name>.<parameter>=<value> for parameters\n"
    )
