"""One rule for every config: each float finite where it is read (issue 25 item 5)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from pydantic import BaseModel

from dadyn.config_file import experiment_config
from dadyn.data.windows import WindowConfig
from dadyn.errors import DadynError
from dadyn.experiment import ExperimentConfig
from dadyn.folder_robot import FolderRobotError, descriptor_to_toml, load_robot_file
from dadyn.plugin import CONFIG_RULES
from dadyn.registry import GROUPS, registry
from dadyn.robot import RobotDescriptor
from dadyn.sim.params import HydroParams, SensorModel, SimSettings
from dadyn.train import TrainConfig
from dadyn_ucat import UCAT_DESCRIPTOR

CORE_MODELS: list[type[BaseModel]] = [
    ExperimentConfig,
    TrainConfig,
    WindowConfig,
    RobotDescriptor,
    HydroParams,
    SimSettings,
    SensorModel,
]


def _nested(model: type[BaseModel]) -> set[type[BaseModel]]:
    """``model`` and every model its fields hold."""
    seen: set[type[BaseModel]] = set()
    todo = [model]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        for f in m.model_fields.values():
            for arg in re.findall(r"[A-Za-z_][A-Za-z0-9_]*", repr(f.annotation)):
                found = getattr(__import__(m.__module__, fromlist=[arg]), arg, None)
                if isinstance(found, type) and issubclass(found, BaseModel):
                    todo.append(found)
    return seen


def test_every_config_model_follows_the_one_rule() -> None:
    models = set().union(*(_nested(m) for m in CORE_MODELS))
    for group in GROUPS:
        for name in registry(group).names():
            models |= _nested(registry(group).load(name).Config)
    lax = sorted(m.__qualname__ for m in models if m.model_config.get("allow_inf_nan") is not False)
    assert lax == []
    assert CONFIG_RULES == {"frozen": True, "extra": "forbid", "allow_inf_nan": False}


@pytest.mark.parametrize(
    "override",
    [
        "train.lr=.inf",
        "train.lr=nan",
        "train.lambda_align=-inf",
        "target_labels.minutes=inf",
        "aligner.params.sigma=nan",
        "source.params.minutes=inf",
    ],
)
def test_an_override_that_is_not_finite_names_its_key(override: str) -> None:
    key = override.split("=")[0]
    with pytest.raises(DadynError) as info:
        experiment_config(None, {}, [override])
    text = str(info.value)
    assert text.startswith("invalid experiment config:")
    assert f"{key}: Input should be a finite number (got " in text
    assert len(text.splitlines()) <= 2


@pytest.mark.parametrize("value", ["inf", "nan", "-inf"])
def test_a_sample_rate_that_is_not_finite_is_refused_in_robot_toml(
    tmp_path: Path, value: str
) -> None:
    text = descriptor_to_toml(UCAT_DESCRIPTOR.model_copy(update={"name": "bot"}))
    path = tmp_path / "robot.toml"
    path.write_text(re.sub(r"^sample_rate = .*$", f"sample_rate = {value}", text, flags=re.M))
    with pytest.raises(FolderRobotError) as info:
        load_robot_file(path)
    assert str(info.value) == (
        f"{path}: sample_rate: Input should be a finite number (got {float(value)!r})"
    )
