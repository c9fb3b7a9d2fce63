"""The SeaBee robot plugin: a descriptor, a config, and recordings read from a folder."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field

from dadyn.data.recording import Recording
from dadyn.fin_layout import cat_fin_layout
from dadyn.plugin import PluginConfig
from dadyn.robot import (
    CameraSpec,
    ImuSpec,
    MissingRobotParameter,
    PressureSpec,
    Robot,
    RobotDescriptor,
    SensorSuite,
    deg,
    micro_g,
    milli_g,
)

SEABEE = RobotDescriptor(
    name="seabee",
    description="SeaBee: a 4 kg four-fin robot (example plugin)",
    mass=4.0,
    length=0.25,
    hull_diameter=0.14,
    fins=cat_fin_layout(
        length=0.25,
        diameter=0.14,
        fin_area=0.008,
        fin_length=0.13,
        amplitude_max=1.0,
        frequency_range=(0.5, 2.5),
    ),
    sensors=SensorSuite(
        imu=ImuSpec(
            rate=100.0,
            gyro_noise_density=deg(0.007),
            gyro_bias_instability=deg(10.0) / 3600,
            gyro_bias_random_walk=deg(1.0) / 3600,
            gyro_turn_on_bias=deg(0.03),
            acc_noise_density=micro_g(100.0),
            acc_bias_instability=milli_g(0.1),
            acc_bias_random_walk=milli_g(0.01),
            acc_turn_on_bias=milli_g(5.0),
            has_magnetometer=True,
            attitude_noise=deg(0.5),
            heading_random_walk=deg(0.05),
        ),
        pressure=PressureSpec(rate=20.0, noise=20.0, resolution=20.0, drift=0.5),
        camera=CameraSpec(
            rate=30.0,
            pose_noise=0.003,
            yaw_noise=deg(0.7),
            dropout_fraction=0.1,
            dropout_burst=(0.2, 1.0),
            outlier_fraction=0.01,
        ),
    ),
    sample_rate=50.0,
)


class SeaBeeConfig(PluginConfig):
    """Where SeaBee's recordings are (frozen, unknown keys refused: from PluginConfig)."""

    data_dir: Path | None = Field(default=None, description="folder of canonical recordings")


class SeaBee(Robot):
    """SeaBee reads its canonical recordings (from ``dadyn import``) from ``data_dir``; without
    one, :class:`~dadyn.robot.MissingRobotParameter` lets dadyn name the key to set
    (``source.params.data_dir`` or ``target.params.data_dir``)."""

    name = "seabee"
    Config = SeaBeeConfig

    def __init__(self, config: SeaBeeConfig | None = None) -> None:
        self.config = config if config is not None else SeaBeeConfig()

    def descriptor(self) -> RobotDescriptor:
        return SEABEE

    def recordings(self) -> list[Recording]:
        if self.config.data_dir is None:
            raise MissingRobotParameter("seabee", "data_dir", "reads its recordings from a folder")
        from dadyn.data.io import read_recording_folder

        return read_recording_folder(self.config.data_dir, descriptor=SEABEE)
