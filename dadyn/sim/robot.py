"""A robot whose recordings come from the simulator, or from a folder of real logs."""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

from pydantic import Field, model_validator

from dadyn.data.recording import Recording
from dadyn.plugin import PluginConfig
from dadyn.robot import Robot, RobotDescriptor
from dadyn.sim.params import HydroParams
from dadyn.sim.scaling import MAX_SCALE, scaled_descriptor, scaled_hydro


class SimulatedRobotConfig(PluginConfig):
    """Where a simulated robot's recordings come from."""

    data_dir: Path | None = Field(
        default=None, description="read canonical recordings from here instead of simulating"
    )
    seed: int = Field(default=0, ge=0, description="simulator seed of the default dataset")
    minutes: float = Field(default=20.0, gt=0, description="minutes of training data")
    cache_dir: Path | None = Field(
        default=None,
        description="folder of the simulated-dataset cache (default $DADYN_CACHE_DIR/sim, "
        "else ~/.cache/dadyn/sim)",
    )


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
        """Recordings from ``data_dir`` when set, else the (cached) simulated default dataset."""
        if self.config.data_dir is not None:
            from dadyn.data.io import read_recording_folder

            return read_recording_folder(self.config.data_dir, descriptor=self.descriptor())
        from dadyn.sim.dataset import default_dataset

        return default_dataset(
            self.descriptor(),
            self.hydrodynamics(),
            seed=self.config.seed,
            minutes=self.config.minutes,
            cache_dir=self.config.cache_dir,
        )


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
        raise ValueError(str(exc)) from None
    if not isinstance(plugin, SimulatedRobot):
        raise ValueError(f"robot {name!r} is not simulated: it has no hydrodynamic parameters")
    return plugin
