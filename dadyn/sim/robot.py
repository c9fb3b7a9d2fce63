"""A robot whose recordings come from the simulator, or from a folder of real logs."""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

from pydantic import Field, field_validator, model_validator

from dadyn.data.label_mode import LabelMode
from dadyn.data.recording import Recording
from dadyn.errors import DadynError
from dadyn.plugin import PluginConfig
from dadyn.robot import Robot, RobotDescriptor
from dadyn.sim.params import DEFAULT_SETTINGS, HydroParams, SimSettings, odd_median_window
from dadyn.sim.plan import N_TEST, TEST_MINUTES, VAL_MINUTES, SplitMinutes, split_minutes
from dadyn.sim.scaling import MAX_SCALE, scaled_descriptor, scaled_hydro

LABEL_PARAMS: tuple[str, ...] = (
    "labels",
    "label_median_window",
    "label_smoothing_window",
    "label_max_gap",
    "label_outlier_threshold",
    "label_bias_window",
    "label_accelerometer",
)
"""The robot parameters that choose the label pipeline: the :class:`SimSettings` fields of the
same names (so they enter the dataset cache key)."""


def _label_field(name: str) -> Any:
    """A config field with the default, constraints and description of ``SimSettings.name``."""
    info = SimSettings.model_fields[name]
    return Field(default=info.default, description=info.description, **_bounds(info))


def _bounds(info: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for meta in info.metadata:
        for key in ("gt", "ge", "lt", "le"):
            if getattr(meta, key, None) is not None:
                out[key] = getattr(meta, key)
    return out


class SimulatedRobotConfig(PluginConfig):
    """Where a simulated robot's recordings come from, and how they are labelled."""

    data_dir: Path | None = Field(
        default=None, description="read canonical recordings from here instead of simulating"
    )
    seed: int = Field(default=0, ge=0, description="simulator seed of the default dataset")
    minutes: float = Field(default=20.0, gt=0, description="minutes of training data")
    val_minutes: float | None = Field(
        default=None,
        gt=0,
        description=f"minutes of the validation recording (default {VAL_MINUTES:g})",
    )
    test_minutes: float | None = Field(
        default=None,
        gt=0,
        description=f"minutes of each of the {N_TEST} test recordings (default {TEST_MINUTES:g})",
    )
    cache_dir: Path | None = Field(
        default=None,
        description="folder of the simulated-dataset cache (default $DADYN_CACHE_DIR/sim, "
        "else ~/.cache/dadyn/sim)",
    )
    labels: LabelMode = _label_field("labels")
    label_median_window: int = _label_field("label_median_window")
    label_smoothing_window: float = _label_field("label_smoothing_window")
    label_max_gap: float = _label_field("label_max_gap")
    label_outlier_threshold: float = _label_field("label_outlier_threshold")
    label_bias_window: float = _label_field("label_bias_window")
    label_accelerometer: bool = _label_field("label_accelerometer")

    @field_validator("label_median_window")
    @classmethod
    def _odd_median_window(cls, value: int) -> int:
        return odd_median_window(value)

    @model_validator(mode="after")
    def _labels_are_simulated(self) -> SimulatedRobotConfig:
        changed = [k for k in LABEL_PARAMS if getattr(self, k) != getattr(DEFAULT_SETTINGS, k)]
        if changed and self.data_dir is not None:
            value = getattr(self, changed[0])
            raise ValueError(
                f"{changed[0]}={value} with data_dir={str(self.data_dir)!r}: recordings read "
                "from a folder keep their labels; drop it, or relabel the logs with dadyn "
                "import --labels"
            )
        return self

    def splits(self) -> SplitMinutes | None:
        """The validation and test minutes of this robot's dataset (None: the defaults)."""
        return split_minutes(self.val_minutes, self.test_minutes)

    def sim_settings(self) -> SimSettings:
        """The simulator settings of this robot's recordings: the defaults with the label
        parameters replaced."""
        return DEFAULT_SETTINGS.model_copy(update={k: getattr(self, k) for k in LABEL_PARAMS})


class ScaledRobotConfig(SimulatedRobotConfig):
    """A built-in simulated robot's parameters: where its recordings come from, and the scale
    of its design (:mod:`dadyn.sim.scaling`)."""

    scale: float = Field(
        default=1.0,
        gt=0,
        le=MAX_SCALE,
        allow_inf_nan=False,
        description="geometric scale s of the design: lengths × s, areas × s², mass × s³, "
        "inertia × s⁵, fin frequencies × s^-½ (Froude); the copy is named <robot>@<s>",
    )

    @model_validator(mode="after")
    def _logs_are_not_rescaled(self) -> ScaledRobotConfig:
        if self.scale != 1.0 and self.data_dir is not None:
            raise ValueError(
                f"scale={self.scale:g} with data_dir={str(self.data_dir)!r}: a real robot's "
                "logs cannot be rescaled; drop scale, or data_dir to simulate the scaled copy"
            )
        return self


class SimulatedRobot(Robot):
    """Base of robots that ship hydrodynamic parameters and simulate their default dataset."""

    Config = SimulatedRobotConfig

    def __init__(self, config: SimulatedRobotConfig | None = None) -> None:
        self.config = config if config is not None else self.Config()

    @abstractmethod
    def hydrodynamics(self) -> HydroParams:
        """Per-robot hydrodynamic parameters, each documented with its source tag."""

    def recordings(self) -> list[Recording]:
        """Recordings from ``data_dir`` when set, else the (cached) simulated default dataset,
        labelled as the config's ``labels`` and ``label_*`` parameters say."""
        if self.config.data_dir is not None:
            from dadyn.data.io import read_recording_folder

            return read_recording_folder(self.config.data_dir, descriptor=self.descriptor())
        from dadyn.sim.budget import check_dataset_minutes
        from dadyn.sim.dataset import default_dataset

        name = self.descriptor().name
        check_dataset_minutes(
            self.config.minutes,
            self.descriptor().sample_rate,
            flag=f"robot {name!r}: minutes",
            budget_flag="the budget",
            splits=self.config.splits(),
        )
        return default_dataset(
            self.descriptor(),
            self.hydrodynamics(),
            seed=self.config.seed,
            minutes=self.config.minutes,
            cache_dir=self.config.cache_dir,
            settings=self.sim_settings(),
            splits=self.config.splits(),
        )

    def sim_settings(self) -> SimSettings:
        """The simulator settings of this robot's dataset (its label parameters in place)."""
        return self.config.sim_settings()


class FixedSimulatedRobot(SimulatedRobot):
    """A simulated robot given by two constants: subclasses set ``robot_descriptor`` and
    ``robot_hydro`` (the built-in robots' descriptor and hydrodynamics modules).

    Its ``scale`` parameter gives the same design at another size
    (:func:`~dadyn.sim.scaling.scaled_descriptor`, :func:`~dadyn.sim.scaling.scaled_hydro`);
    at ``scale=1`` the two constants themselves.
    """

    Config = ScaledRobotConfig
    robot_descriptor: ClassVar[RobotDescriptor]
    robot_hydro: ClassVar[HydroParams]

    def __init__(self, config: ScaledRobotConfig | None = None) -> None:
        super().__init__(config)
        self.config: ScaledRobotConfig
        self._descriptor = scaled_descriptor(self.robot_descriptor, self.config.scale)
        self._hydro = scaled_hydro(self.robot_hydro, self.config.scale)

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        missing = [a for a in ("robot_descriptor", "robot_hydro") if not hasattr(cls, a)]
        if missing:
            raise TypeError(f"{cls.__name__} must set the class attribute(s) {', '.join(missing)}")

    def descriptor(self) -> RobotDescriptor:
        return self._descriptor

    def hydrodynamics(self) -> HydroParams:
        return self._hydro


def simulated_robot(name: str, params: Mapping[str, Any] | None = None) -> SimulatedRobot:
    """The robot plugin ``name`` (with ``params``, e.g. ``{"scale": 0.5}``) from the robot
    registry, checked to be a simulated one.

    Raises
    ------
    ValueError
        No such robot plugin, or it has no hydrodynamic parameters to simulate with.
    """
    from dadyn.registry import PluginError, registry

    try:
        plugin = registry("robots").create(name, params)
    except PluginError as exc:
        raise DadynError(str(exc)) from None
    if not isinstance(plugin, SimulatedRobot):
        raise DadynError(f"robot {name!r} is not simulated: it has no hydrodynamic parameters")
    return plugin
