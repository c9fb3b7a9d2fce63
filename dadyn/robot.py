"""Robot descriptors (geometry, fins, sensors), scale ratios and the Robot interface.

Frames and units: SI throughout. The body frame is x forward, y left (port), z up; angles are
right-handed about those axes, so a positive yaw rate turns the robot to the left.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from typing import TYPE_CHECKING, Annotated, Literal, Self

import numpy as np
from pydantic import AfterValidator, BaseModel, Field, model_validator

from dadyn.errors import DadynError
from dadyn.plugin import CONFIG_RULES, Plugin

if TYPE_CHECKING:
    from dadyn.data.recording import Recording

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


def _unit(v: tuple[float, float, float]) -> tuple[float, float, float]:
    n = math.sqrt(sum(c * c for c in v))
    if n < 1e-9:
        raise ValueError(f"direction {v} has zero length")
    return (v[0] / n, v[1] / n, v[2] / n)


UnitVec3 = Annotated[tuple[float, float, float], AfterValidator(_unit)]
Vec3 = tuple[float, float, float]


def _ordered(r: tuple[float, float]) -> tuple[float, float]:
    if r[0] > r[1]:
        raise ValueError(f"range {r} has its lower bound above its upper bound")
    return r


Range = Annotated[tuple[float, float], AfterValidator(_ordered)]


class _Frozen(BaseModel):
    model_config = CONFIG_RULES


class FinSpec(_Frozen):
    """One oscillating fin: where it sits, how it turns and what it can be commanded to do.

    The fin angle is ``θ(t) = A·sin(2π f t) + φc`` about ``shaft_axis``; the mean thrust points
    along ``reference_direction`` rotated about the shaft by ``φc``.
    """

    name: str
    role: Literal["lateral", "vertical"] = Field(
        description="lateral fins sweep their offset through ±π; vertical fins stay near 0"
    )
    position: Vec3 = Field(description="fin root in the body frame [m]")
    shaft_axis: UnitVec3 = Field(description="unit shaft axis in the body frame")
    reference_direction: UnitVec3 = Field(
        description="unit mean-thrust direction at zero offset, perpendicular to the shaft"
    )
    area: Positive = Field(description="blade area S [m²]")
    length: Positive = Field(description="blade span L_f from the root [m]")
    chord: Positive | None = Field(
        default=None, description="mean chord c [m]; defaults to area / length"
    )
    amplitude_range: Range = Field(description="oscillation amplitude A [rad]")
    offset_range: Range = Field(description="oscillation offset φc [rad]")
    frequency_range: Range = Field(description="oscillation frequency f [Hz]")

    @model_validator(mode="after")
    def _check(self) -> Self:
        dot = sum(a * b for a, b in zip(self.shaft_axis, self.reference_direction, strict=True))
        if abs(dot) > 1e-6:
            raise ValueError(
                f"fin {self.name!r}: reference_direction must be perpendicular to shaft_axis "
                f"(dot product {dot:.3g})"
            )
        if self.chord is None:
            object.__setattr__(self, "chord", self.area / self.length)
        if self.amplitude_range[0] < 0:
            raise ValueError(f"fin {self.name!r}: amplitude_range must be non-negative")
        if self.frequency_range[0] <= 0:
            raise ValueError(f"fin {self.name!r}: frequency_range must be positive")
        return self


class ImuSpec(_Frozen):
    """Inertial sensor figures in SI units (convert datasheet units with the helpers below)."""

    model: str = ""
    rate: Positive = Field(description="output rate [Hz]")
    gyro_noise_density: NonNegative = Field(description="[rad/s/√Hz]")
    gyro_bias_instability: NonNegative = Field(description="[rad/s]")
    gyro_bias_random_walk: NonNegative = Field(description="[rad/s/√s]")
    gyro_turn_on_bias: NonNegative = Field(
        description="1σ residual bias after start-up calibration [rad/s]"
    )
    acc_noise_density: NonNegative = Field(description="[m/s²/√Hz]")
    acc_bias_instability: NonNegative = Field(description="[m/s²]")
    acc_bias_random_walk: NonNegative = Field(description="[m/s²/√s]")
    acc_turn_on_bias: NonNegative = Field(description="1σ residual bias [m/s²]")
    has_magnetometer: bool = Field(description="without one, the heading estimate drifts")
    attitude_noise: NonNegative = Field(description="roll/pitch estimate noise, 1σ [rad]")
    heading_random_walk: NonNegative = Field(
        description="heading estimate drift [rad/√s] (random walk)"
    )


class PressureSpec(_Frozen):
    """Absolute pressure (depth) sensor."""

    model: str = ""
    rate: Annotated[float, Field(gt=0, le=30)] = Field(description="update rate [Hz], ≤ 30")
    noise: NonNegative = Field(description="white noise, 1σ [Pa]")
    resolution: NonNegative = Field(description="quantisation step [Pa]")
    drift: NonNegative = Field(description="slow drift [Pa/√s] (random walk)")


class CameraSpec(_Frozen):
    """Camera tracking fiducial markers: the source of pose ground truth."""

    model: str = ""
    rate: Positive = Field(description="frame rate [Hz]")
    pose_noise: NonNegative = Field(description="position noise at 1 m range, 1σ [m]")
    yaw_noise: NonNegative = Field(description="marker yaw noise, 1σ [rad]")
    dropout_fraction: Annotated[float, Field(ge=0, lt=1)] = Field(
        description="fraction of frames without a marker"
    )
    dropout_burst: Range = Field(description="length of a dropout burst [s]")
    outlier_fraction: Annotated[float, Field(ge=0, lt=1)] = Field(
        description="fraction of frames with a gross pose error ('flip')"
    )


class SensorSuite(_Frozen):
    imu: ImuSpec
    pressure: PressureSpec
    camera: CameraSpec


class ScaleRatios(_Frozen):
    """Ratios of one robot's figures to another's (``self / other``)."""

    length: float
    diameter: float
    fin_area: float
    fin_length: float
    mass: float


class RobotDescriptor(_Frozen):
    """What dadyn knows of a robot's body: geometry, mass, fins, sensors and sample rate."""

    name: str
    description: str = ""
    mass: Positive = Field(description="in air [kg]")
    length: Positive = Field(description="hull length [m]")
    hull_diameter: Positive = Field(description="[m]")
    fins: tuple[FinSpec, ...] = Field(min_length=1)
    sensors: SensorSuite
    sample_rate: Positive = Field(description="rate of the canonical recordings [Hz]")

    @model_validator(mode="after")
    def _unique_fin_names(self) -> Self:
        names = [f.name for f in self.fins]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"robot {self.name!r}: duplicate fin names {dup}")
        return self

    @property
    def n_fins(self) -> int:
        return len(self.fins)

    @property
    def mean_fin_area(self) -> float:
        return float(np.mean([f.area for f in self.fins]))

    @property
    def mean_fin_length(self) -> float:
        return float(np.mean([f.length for f in self.fins]))

    def scale_ratios(self, other: RobotDescriptor) -> ScaleRatios:
        """Length, diameter, fin area, fin length and mass of ``self`` over ``other``."""
        return ScaleRatios(
            length=self.length / other.length,
            diameter=self.hull_diameter / other.hull_diameter,
            fin_area=self.mean_fin_area / other.mean_fin_area,
            fin_length=self.mean_fin_length / other.mean_fin_length,
            mass=self.mass / other.mass,
        )


class Robot(Plugin):
    """A robot plugin: gives its descriptor and its recordings.

    Built-in robots simulate their recordings; a user's robot reads them from its logs.
    """

    @abstractmethod
    def descriptor(self) -> RobotDescriptor:
        """The robot's body, fins and sensors."""

    @abstractmethod
    def recordings(self) -> list[Recording]:
        """The robot's canonical recordings, each with its split hint.

        Where they come from (a folder, a simulator and its cache) is the plugin's own
        config, so the core asks for them with no arguments."""


class MissingRobotParameter(DadynError):
    """A robot's recordings need a parameter its config leaves unset (``data_dir``).

    A plugin raises it from :meth:`Robot.recordings`, which does not know the robot's role;
    :func:`recordings_as` names the key where the run sets it (``source.params.data_dir``).
    """

    def __init__(self, robot: str, param: str, why: str, role: str | None = None) -> None:
        self.robot, self.param, self.why, self.role = robot, param, why, role
        if role is None:
            where = f"source.params.{param} or target.params.{param}"
        else:
            where = f"{role}.params.{param} (-o {role}.params.{param}=...)"
        super().__init__(f"robot {robot!r} {why}: set {where}")

    def __reduce__(self) -> tuple[type, tuple[str, str, str, str | None]]:
        return type(self), (self.robot, self.param, self.why, self.role)


def recordings_as(robot: Robot, role: str) -> list[Recording]:
    """``robot.recordings()`` for the run's ``role`` (source or target): a missing parameter
    is named by its key there."""
    try:
        return robot.recordings()
    except MissingRobotParameter as exc:
        raise MissingRobotParameter(exc.robot, exc.param, exc.why, role) from None


def deg(x: float) -> float:
    """Degrees to radians."""
    return math.radians(x)


def deg_per_s_per_rthz(x: float) -> float:
    """Gyro noise density in °/s/√Hz to rad/s/√Hz."""
    return math.radians(x)


def deg_per_hour(x: float) -> float:
    """Gyro bias figure in °/h to rad/s."""
    return math.radians(x) / 3600.0


G0 = 9.80665


def micro_g(x: float) -> float:
    """Accelerometer figure in µg (or µg/√Hz) to m/s² (or m/s²/√Hz)."""
    return x * 1e-6 * G0


def milli_g(x: float) -> float:
    """Accelerometer figure in mg to m/s²."""
    return x * 1e-3 * G0
