"""U-CAT's descriptor. Tags: [P] paper, [D] datasheet, [C] public U-CAT code, [E] estimate."""

from __future__ import annotations

from dadyn.fin_layout import cat_descriptor
from dadyn.robot import (
    CameraSpec,
    ImuSpec,
    PressureSpec,
    SensorSuite,
    deg,
    deg_per_hour,
    deg_per_s_per_rthz,
    micro_g,
    milli_g,
)

UCAT_DESCRIPTOR = cat_descriptor(
    name="ucat",
    description="U-CAT: four-fin biomimetic underwater robot, TalTech (source robot)",
    mass=22.0,  # [P]
    length=0.50,  # [P]
    hull_diameter=0.25,  # [P]
    fin_area=0.020,  # [P]
    fin_length=0.20,  # [P]
    amplitude_max=1.25,  # [P]
    frequency_range=(0.3, 2.3),  # [E]
    sensors=SensorSuite(
        imu=ImuSpec(
            model="Microstrain 3DM-CX5",
            rate=100.0,  # [E]
            gyro_noise_density=deg_per_s_per_rthz(0.005),  # [C, datasheet]
            gyro_bias_instability=deg_per_hour(8.0),  # [C, datasheet]
            gyro_bias_random_walk=deg_per_hour(8.0) / 10.0,  # [E]
            gyro_turn_on_bias=deg(0.01),  # [E] after start-up calibration
            acc_noise_density=micro_g(20.0),  # [C, datasheet]
            acc_bias_instability=milli_g(0.04),  # [C, datasheet]
            acc_bias_random_walk=milli_g(0.04) / 10.0,  # [E]
            acc_turn_on_bias=milli_g(0.5),  # [E]
            has_magnetometer=True,  # [D]
            attitude_noise=deg(0.3),  # [E] 0.2–0.5°
            heading_random_walk=deg(0.02),  # [E] magnetometer-aided
        ),
        pressure=PressureSpec(
            model="Bar30-class",
            rate=30.0,  # [D]
            noise=20.0,  # [E]
            resolution=20.0,  # [D] ≈ 2 mm of water
            drift=0.5,  # [E]
        ),
        camera=CameraSpec(
            model="Realsense D435i",  # [P]
            rate=30.0,  # [D]
            pose_noise=0.002,  # [E] 1–5 mm
            yaw_noise=deg(0.5),  # [E] 0.3–1°
            dropout_fraction=0.10,  # [E] 5–20 %
            dropout_burst=(0.2, 1.0),  # [E]
            outlier_fraction=0.015,  # [E] 1–2 %
        ),
    ),
    sample_rate=50.0,  # [E]
)
