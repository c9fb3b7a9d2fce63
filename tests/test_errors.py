"""The one pydantic error formatter, and the located issue it builds."""

from __future__ import annotations

import pytest
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from dadyn.errors import Issue, validation_issues, validation_message


class Fin(BaseModel):
    model_config = ConfigDict(extra="forbid")
    area: float = Field(gt=0)


class Robot(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str
    fins: list[Fin]

    @field_validator("name")
    @classmethod
    def _no_spaces(cls, value: str) -> str:
        if " " in value:
            raise ValueError("a robot name has no spaces")
        return value


def _error(data: object) -> ValidationError:
    with pytest.raises(ValidationError) as info:
        Robot.model_validate(data)
    return info.value


def test_issues_are_located_by_key_path_with_the_value_quoted() -> None:
    exc = _error({"name": "big bot", "fins": [{"area": 0.1}, {"aera": 0.1, "area": "x" * 80}]})
    assert validation_issues(exc, "robot.toml", Robot) == [
        Issue("robot.toml", "name", "a robot name has no spaces"),
        Issue(
            "robot.toml",
            "fins[1].area",
            "Input should be a valid number, unable to parse string as a number (got "
            f"{repr('x' * 80)[:57]}...)",
        ),
        Issue(
            "robot.toml",
            "fins[1].aera",
            "Extra inputs are not permitted (did you mean 'area'?)",
        ),
    ]


def test_a_message_block_below_a_prefix() -> None:
    exc = _error({"fins": [{"area": -1}], "colour": "red"})
    assert validation_message(exc, "invalid parameters", prefix="robot.params") == (
        "invalid parameters:\n"
        "  robot.params.name: Field required\n"
        "  robot.params.fins[0].area: Input should be greater than 0 (got -1)\n"
        "  robot.params.colour: Extra inputs are not permitted (got 'red')"
    )
    top = _error([1])
    assert validation_message(top, "bad") == (
        "bad: (top level): Input should be a valid dictionary or instance of Robot (got [1])"
    )
