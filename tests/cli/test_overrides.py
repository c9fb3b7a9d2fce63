"""The ``-o key=value`` grammar every command shares (:mod:`dadyn.config_file`): dotted keys,
YAML values, plugin parameters by group and name, and one-line errors naming the item."""

from __future__ import annotations

import math
from typing import Any

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from dadyn.config_file import (
    ConfigFileError,
    Override,
    apply_overrides,
    experiment_config,
    experiment_config_data,
    parse_override,
    parse_overrides,
    split_item,
)
from dadyn.errors import DadynError


@pytest.mark.parametrize(
    ("item", "key", "value"),
    [
        ("train.epochs=5", ("train", "epochs"), 5),
        ("train.lr=1e-3", ("train", "lr"), "1e-3"),
        ("train.lr=0.001", ("train", "lr"), 0.001),
        ("train.detach_dyn_target=false", ("train", "detach_dyn_target"), False),
        ("target_labels.minutes=null", ("target_labels", "minutes"), None),
        ("aligner.params.sigmas=[0.5, 1]", ("aligner", "params", "sigmas"), [0.5, 1]),
        ("rows=paper,baselines", ("rows",), "paper,baselines"),
        (" source.name = ucat", ("source", "name"), "ucat"),
        ("source.params.data_dir=a=b", ("source", "params", "data_dir"), "a=b"),
        ("rows=[unclosed", ("rows",), "[unclosed"),
        ("seed=", ("seed",), None),
    ],
)
def test_an_item_is_a_dotted_key_and_a_yaml_value(
    item: str, key: tuple[str, ...], value: Any
) -> None:
    assert parse_override(item) == Override(item=item, key=key, value=value)


@pytest.mark.parametrize(
    ("item", "message"),
    [
        (
            "train.epochs",
            "override 'train.epochs' is not of the form key=value; give train.epochs=<value>",
        ),
        ("=5", "override '=5' is not of the form key=value; give the key before '=': <key>=5"),
        (
            "train..epochs=5",
            "override 'train..epochs=5': the key 'train..epochs' has an empty part; join its "
            "parts with single dots, e.g. train.epochs",
        ),
        (
            "aligners.mmd=0.5",
            "override 'aligners.mmd=0.5': give the plugin and its parameter, "
            "aligners.<name>.<parameter>=<value>",
        ),
        (
            "encoders=gru",
            "override 'encoders=gru': give the plugin and its parameter, "
            "encoders.<name>.<parameter>=<value>",
        ),
    ],
)
def test_a_bad_item_is_one_line_naming_it_and_the_fix(item: str, message: str) -> None:
    with pytest.raises(ConfigFileError) as info:
        parse_overrides([item])
    assert str(info.value) == message
    assert isinstance(info.value, DadynError)


def test_plugin_parameters_are_split_from_config_keys_by_group() -> None:
    items = [
        "train.batch_size=128",
        "aligners.mmd.sigma=0.5",
        "encoders.gru.hidden=64",
        "aligners.mmd.sigmas=[1, 2]",
        "aligners.kl.ridge=0.1",
        "robots.ucat.scale=0.5",
        "window.stride=2",
    ]
    overrides = parse_overrides(items)
    assert [o.item for o in overrides.config] == ["train.batch_size=128", "window.stride=2"]
    assert overrides.params("aligners") == {
        "mmd": {"sigma": 0.5, "sigmas": [1, 2]},
        "kl": {"ridge": 0.1},
    }
    assert overrides.params("encoders") == {"gru": {"hidden": 64}}
    assert overrides.params("probes") == {}
    rest = overrides.without("aligners", "encoders")
    assert rest.config == overrides.config
    assert [o.item for o in rest.plugins] == ["robots.ucat.scale=0.5"]


def test_a_misspelt_group_is_a_config_key_refused_with_a_close_match() -> None:
    assert [o.key[0] for o in parse_overrides(["alignr.mmd.sigma=1"]).config] == ["alignr"]
    with pytest.raises(ConfigFileError) as info:
        experiment_config(None, {}, ["alignr.mmd.sigma=1"])
    assert str(info.value) == (
        "invalid experiment config: alignr: Extra inputs are not permitted "
        "(did you mean 'aligner'?)"
    )


def test_a_plugin_parameter_reaches_every_component_that_is_that_plugin() -> None:
    data = experiment_config_data(
        None, {}, ["aligners.mmd.sigma=0.5", "encoders.cnn.dense=true", "robots.ucat.scale=0.5"]
    )
    assert data["aligner"]["params"]["sigma"] == 0.5
    assert data["encoder"]["params"]["dense"] is True
    assert data["baseline_encoder"]["params"]["dense"] is True
    assert data["source"]["params"]["scale"] == 0.5
    assert "scale" not in data["target"].get("params", {})
    gru = experiment_config_data(None, {"encoder.name": "gru"}, ["encoders.gru.hidden=16"])
    assert gru["encoder"] == {"name": "gru", "params": {"hidden": 16}}
    assert "hidden" not in gru["baseline_encoder"]["params"]


def test_parameters_of_a_plugin_the_config_does_not_use_are_refused() -> None:
    with pytest.raises(ConfigFileError) as info:
        experiment_config_data(None, {}, ["aligners.kl.ridge=1"])
    assert str(info.value) == (
        "override 'aligners.kl.ridge=1': no component of the config is the aligners plugin 'kl' "
        "(aligner: mmd); name that plugin first (-o aligner.name=kl) or set "
        "aligner.params.ridge instead"
    )
    assert experiment_config_data(None, {"aligner.name": "kl"}, ["aligners.kl.ridge=1"])["aligner"][
        "params"
    ] == {"ridge": 1}


def test_flags_are_set_as_given_and_overrides_come_after_them() -> None:
    data = experiment_config_data(None, {"rows": "on", "train.epochs": 3}, [])
    assert data["rows"] == "on"
    assert data["train"]["epochs"] == 3
    assert (
        experiment_config_data(None, {"train.epochs": 3}, ["train.epochs=4"])["train"]["epochs"]
        == 4
    )


def test_a_key_below_a_value_is_refused_with_the_key() -> None:
    with pytest.raises(ConfigFileError) as info:
        apply_overrides({}, ["seed=1", "seed.x=2"])
    assert str(info.value) == (
        "override 'seed.x=2': seed is 1, not a table; set seed itself or drop the value that "
        "replaces its table"
    )


def test_the_grid_splits_its_items_with_the_same_grammar() -> None:
    assert split_item("train.lambda_align=0,0.5", "--grid") == (("train", "lambda_align"), "0,0.5")
    with pytest.raises(ConfigFileError, match=r"^--grid 'x' is not of the form key=value"):
        split_item("x", "--grid")


_PART = st.from_regex(r"[a-z][a-z0-9_]{0,8}", fullmatch=True)
_VALUE = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**9), 10**9),
    st.floats(allow_nan=False, width=64),
    st.from_regex(r"[A-Za-z][A-Za-z0-9_./-]{0,12}", fullmatch=True),
    st.lists(st.integers(-100, 100), max_size=4),
)


def _text(value: Any) -> str:
    """``value`` as a user writes it after ``=``: one line of YAML."""
    return (
        yaml.safe_dump(value, default_flow_style=True, width=math.inf)
        .removesuffix("\n...\n")
        .strip()
    )


@given(st.lists(_PART, min_size=1, max_size=4), _VALUE)
def test_an_item_written_from_a_key_and_a_value_parses_back_to_them(
    parts: list[str], value: Any
) -> None:
    item = f"{'.'.join(parts)}={_text(value)}"
    parsed = parse_override(item)
    assert parsed.key == tuple(parts)
    assert parsed.value == value
    nested = apply_overrides({}, [item])
    for part in parts[:-1]:
        nested = nested[part]
    assert nested[parts[-1]] == value
