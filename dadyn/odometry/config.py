"""The fused-odometry filter's noise figures: from the robot's sensor datasheet where one says
them, a priori (and configurable) for the motion and the velocity estimator.

From :class:`~dadyn.robot.SensorSuite`: the gyro's noise density, its bias (turn-on and
instability as the start's std, random walk as its drift), whether the IMU has a magnetometer
(the yaw update's default) and its attitude noise (the yaw update's std), the pressure
sensor's noise and resolution (the depth update's std) and rate, the camera's pose noise (the
fixes' std and the NEES's reference noise). Not from any recording: the velocity's random
walk, the depth's, and the estimator's error (white std for rows without a variance, and its
slow part).
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from dadyn.robot import G0, RobotDescriptor

_Pos = Annotated[float, Field(gt=0)]
_NonNeg = Annotated[float, Field(ge=0)]


class OdometryConfig(BaseModel):
    """Noise figures and options of :class:`~dadyn.odometry.filter.OdometryFilter`.

    Units are SI; ``*_noise`` and ``*_walk`` are densities (per √Hz, or per √s).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    velocity_std: _Pos = Field(
        0.03, description="white std of a velocity estimate without its own variance [m/s]"
    )
    velocity_bias_std: _NonNeg = Field(
        0.01, description="std of the estimator's slow error (Gauss–Markov) [m/s]"
    )
    velocity_bias_time: _Pos = Field(300.0, description="its time constant [s]")
    initial_velocity_std: _Pos = Field(0.1, description="the velocity's std at the start [m/s]")
    acceleration_noise: _Pos = Field(0.02, description="velocity random walk [m/s²/√Hz]")
    depth_rate_noise: _Pos = Field(0.02, description="depth random walk [m/s/√Hz]")
    gyro_noise: _Pos = Field(1.4e-4, description="gyro z noise density [rad/s/√Hz]")
    gyro_bias_std: _NonNeg = Field(1e-3, description="gyro z bias at the start, 1σ [rad/s]")
    gyro_bias_walk: _NonNeg = Field(1e-5, description="gyro z bias random walk [rad/s/√s]")
    yaw_updates: bool = Field(
        False, description="update with the IMU's yaw (only informative with a magnetometer)"
    )
    yaw_std: _Pos = Field(0.012, description="the IMU yaw's std [rad]")
    depth_std: _Pos = Field(0.003, description="depth from pressure, 1σ [m]")
    pressure_rate: _Pos = Field(30.0, description="the pressure sensor's update rate [Hz]")
    water_density: _Pos = Field(1000.0, description="ρ [kg/m³]")
    atmospheric_pressure: _Pos = Field(101_325.0, description="p_atm [Pa]")
    depth_sign_tolerance: _Pos = Field(
        0.1, description="a median depth above the surface by more than this is refused [m]"
    )
    fix_every: _Pos | None = Field(None, description="a camera position fix every N s, or none")
    fix_std: _Pos = Field(0.005, description="a position fix's std per axis [m]")
    fix_window: _Pos = Field(
        0.5, description="a camera fix is the median of the poses over this many seconds [s]"
    )
    fix_gate: _Pos | None = Field(
        None, description="drop a fix beyond this squared Mahalanobis distance (None: never)"
    )
    initial_heading_std: _Pos = Field(0.014, description="the start heading's std [rad]")

    def depth(self, pressure: float) -> float:
        """Depth [m, positive down] from an absolute pressure [Pa]."""
        return (pressure - self.atmospheric_pressure) / (self.water_density * G0)


def from_descriptor(descriptor: RobotDescriptor, **overrides: object) -> OdometryConfig:
    """The figures of ``descriptor``'s sensors (the module docstring says which), then
    ``overrides`` (any field of :class:`OdometryConfig`)."""
    imu, pressure, camera = (
        descriptor.sensors.imu,
        descriptor.sensors.pressure,
        descriptor.sensors.camera,
    )
    quantisation = pressure.resolution / math.sqrt(12.0)
    rho_g = float(overrides.get("water_density", 1000.0)) * G0  # type: ignore[arg-type]
    figures: dict[str, object] = {
        "gyro_noise": max(imu.gyro_noise_density, 1e-9),
        "gyro_bias_std": math.hypot(imu.gyro_turn_on_bias, imu.gyro_bias_instability),
        "gyro_bias_walk": imu.gyro_bias_random_walk,
        "yaw_updates": imu.has_magnetometer,
        "yaw_std": max(imu.attitude_noise, 1e-6),
        "depth_std": max(math.hypot(pressure.noise, quantisation) / rho_g, 1e-6),
        "pressure_rate": pressure.rate,
        "fix_std": max(camera.pose_noise, 1e-6),
        "initial_heading_std": max(camera.yaw_noise, 1e-6),
    }
    figures.update(overrides)
    return OdometryConfig.model_validate(figures)
