"""A robot whose recordings come from the simulator, or from a folder of real logs."""

from __future__ import annotations

from abc import abstractmethod
from pathlib import Path

from pydantic import Field

from dadyn.data.recording import Recording
from dadyn.plugin import PluginConfig
from dadyn.robot import Robot
from dadyn.sim.params import HydroParams


class SimulatedRobotConfig(PluginConfig):
    """Where a simulated robot's recordings come from."""

    data_dir: Path | None = Field(
        default=None, description="read canonical recordings from here instead of simulating"
    )
    seed: int = Field(default=0, description="simulator seed of the default dataset")
    minutes: float = Field(default=20.0, gt=0, description="minutes of training data")


class SimulatedRobot(Robot):
    """Base of robots that ship hydrodynamic parameters and simulate their default dataset."""

    Config = SimulatedRobotConfig

    def __init__(self, config: SimulatedRobotConfig | None = None) -> None:
        self.config = config if config is not None else self.Config()

    @abstractmethod
    def hydrodynamics(self) -> HydroParams:
        """Per-robot hydrodynamic parameters, each documented with its source tag."""

    def recordings(self, cache_dir: Path | None = None) -> list[Recording]:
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
            cache_dir=cache_dir,
        )
