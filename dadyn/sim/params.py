"""Per-robot hydrodynamic parameters and the simulator's numerical and sensor-model settings.

:class:`HydroParams` holds the figures a robot plugin ships next to its descriptor (each tagged in
the plugin with its source: [P] paper, [D] datasheet, [C] public code, [L] literature, [E]
engineering estimate). Geometry, mass, fins and sensor datasheet figures come from the
:class:`~dadyn.robot.RobotDescriptor`; added mass, drag areas and strip-theory rotational drag are
computed from it (:mod:`dadyn.sim.body`), never hard-coded here.

:class:`SimSettings` and :class:`SensorModel` are the simulator's own choices (integration rate,
blade elements, on-board depth hold, error-process time constants); they are the same for every
robot and enter the dataset cache key.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, Field, field_validator

from dadyn.data.label_mode import LabelMode
from dadyn.plugin import CONFIG_RULES

Vec3 = tuple[float, float, float]
NonNeg = Annotated[float, Field(ge=0)]


class _Frozen(BaseModel):
    model_config = CONFIG_RULES


class HydroParams(_Frozen):
    """Hydrodynamic and mass-distribution figures of one robot (the [E] figures of sim-physics).

    Body frame: origin at the hull centre, which is the centre of buoyancy; x forward, y left,
    z up. The centre of gravity sits ``bg`` below it.
    """

    rho: float = Field(default=1000.0, gt=0, description="water density [kg/m³]")
    buoyancy_ratio: float = Field(default=1.0, gt=0, description="buoyancy / weight")
    bg: float = Field(gt=0, description="metacentric height: CB above CG [m]")
    inertia: Vec3 = Field(description="rigid-body Ixx, Iyy, Izz about the CG [kg·m²]")
    drag_coefficients: tuple[NonNeg, NonNeg, NonNeg] = Field(
        description="quadratic drag C_d in surge, sway, heave; surge on the frontal disc π D²/4, "
        "sway and heave on the side rectangle L·D (sway and heave C_d also give the strip-theory "
        "yaw and pitch drag)"
    )
    roll_drag: NonNeg = Field(
        default=0.0, description="quadratic roll damping of the bare hull K_pp [kg·m²]"
    )
    linear_damping_time: tuple[float, float, float, float, float, float] = Field(
        description="linear damping time constants T per DOF: D_lin = (m + A) / T [s]"
    )
    thrust_coefficient: float = Field(default=0.5, ge=0, description="C_T of the mean thrust")
    advance_ratio_zero: float = Field(default=3.0, gt=0, description="J₀: thrust vanishes at J₀")
    normal_force_coefficient: float = Field(
        default=1.2, ge=0, description="C_N of the blade-element normal force"
    )
    fin_flexibility: float = Field(
        default=0.6, ge=0, le=1, description="factor on the oscillating blade forces (silicone)"
    )
    servo_lag: float = Field(default=0.03, gt=0, description="first-order servo time constant [s]")
    pressure_port: Vec3 = Field(
        default=(0.0, 0.0, 0.0), description="pressure sensor position in the body frame [m]"
    )
    pressure_coefficient: float = Field(
        default=0.0, description="C_p of the dynamic pressure ½ ρ C_p |v|² at the port"
    )


def odd_median_window(value: int) -> int:
    """``value`` if it is odd (a running median is centred on a frame), else a ValueError."""
    if value % 2 == 0:
        raise ValueError(f"the label median window must be an odd number of frames, got {value}")
    return value


class SimSettings(_Frozen):
    """Numerics, the on-board depth hold and the label pipeline (the same for every robot;
    a simulated robot's ``labels`` and ``label_*`` parameters replace the label fields)."""

    rate: float = Field(
        default=500.0,
        ge=500.0,
        description="RK4 rate [Hz]; a multiple of the IMU rate and of the sample rate",
    )
    blade_elements: int = Field(default=4, ge=1, le=16, description="Gauss points along a fin")
    depth_ref: float = Field(default=1.0, gt=0, description="depth the robot holds [m]")
    depth_kp: float = Field(
        default=1.0, ge=0, description="lateral-fin offset correction per metre [rad/m]"
    )
    depth_kd: float = Field(default=3.0, ge=0, description="... per m/s of depth rate [rad·s/m]")
    depth_max_correction: float = Field(
        default=0.3, ge=0, le=1.0, description="largest offset correction [rad]"
    )
    label_median_window: int = Field(
        default=7, ge=1, description="median filter of the label pipeline [frames] (odd)"
    )
    label_smoothing_window: float = Field(
        default=0.7, gt=0, description="Savitzky–Golay window of the label pipeline [s]"
    )
    label_max_gap: float = Field(
        default=0.25, gt=0, description="longest gap between camera frames that is bridged [s]"
    )
    label_outlier_threshold: float = Field(
        default=5.0, gt=0, description="camera outlier threshold [robust standard deviations]"
    )
    labels: LabelMode = Field(
        default="poses",
        description="label pipeline: poses (camera only, the paper's) or fused (gyro heading "
        "and yaw rate, accelerometer above the smoother's cutoff; dadyn.data.fused_labels)",
    )
    label_bias_window: float = Field(
        default=30.0, gt=0, description="fused labels: window of the gyro-bias fit [s]"
    )
    label_accelerometer: bool = Field(
        default=True, description="fused labels: the fast part of vx, vy from the accelerometer"
    )

    @field_validator("label_median_window")
    @classmethod
    def _odd_median_window(cls, value: int) -> int:
        return odd_median_window(value)

    def label_params(self) -> dict[str, Any]:
        """The label pipeline's keyword arguments for
        :func:`dadyn.data.fused_labels.labels_from_table` (mode included)."""
        return {
            "mode": self.labels,
            "median_window": self.label_median_window,
            "smoothing_window": self.label_smoothing_window,
            "max_gap": self.label_max_gap,
            "outlier_threshold": self.label_outlier_threshold,
            "bias_window": self.label_bias_window,
            "accelerometer": self.label_accelerometer,
        }


class SensorModel(_Frozen):
    """Time constants and shapes of the simulated error processes ([E], shared by all robots)."""

    p_atm: float = Field(default=101_325.0, gt=0, description="atmospheric pressure [Pa]")
    bias_time: float = Field(
        default=300.0, gt=0, description="correlation time of the bias-instability process [s]"
    )
    attitude_error_time: float = Field(
        default=1.0, gt=0, description="correlation time of the roll/pitch estimate error [s]"
    )
    camera_range: tuple[float, float, float] = Field(
        default=(1.0, 0.3, 20.0),
        description="marker range: mean [m], spread [m], correlation time [s]; pose noise ∝ range",
    )
    camera_range_limits: tuple[float, float] = Field(default=(0.4, 2.5), description="[m]")
    outlier_position: tuple[float, float] = Field(
        default=(0.03, 0.15), description="outlier ('flip') position error per metre of range"
    )
    outlier_yaw: tuple[float, float] = Field(
        default=(0.15, 0.6), description="outlier yaw error magnitude range [rad]"
    )


DEFAULT_SETTINGS = SimSettings()
DEFAULT_SENSOR_MODEL = SensorModel()
