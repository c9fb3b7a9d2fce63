"""Micro-CAT's descriptor. Tags: [P] paper, [D] datasheet, [E] estimate."""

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

MICROCAT_DESCRIPTOR = cat_descriptor(
    name="microcat",
    description="Micro-CAT: 1.5 kg four-fin sibling of U-CAT, TalTech (target robot)",
    mass=1.5,  # [P]
    length=0.15,  # [P]
    hull_diameter=0.10,  # [P]
    fin_area=0.005,  # [P]
    fin_length=0.11,  # [P]
    amplitude_max=0.96,  # [P]
    frequency_range=(0.5, 3.0),  # [E]
    sensors=SensorSuite(
        imu=ImuSpec(
            model="TDK ICM-20608-G",
            rate=100.0,  # [E]
            gyro_noise_density=deg_per_s_per_rthz(0.008),  # [D]
            gyro_bias_instability=deg_per_hour(30.0),  # [E] consumer MEMS
            gyro_bias_random_walk=deg_per_hour(30.0) / 10.0,  # [E]
            gyro_turn_on_bias=deg(0.05),  # [E] residual of ±5 °/s after calibration: ~3 °/min
            acc_noise_density=micro_g(250.0),  # [D]
            acc_bias_instability=milli_g(0.2),  # [E]
            acc_bias_random_walk=milli_g(0.2) / 10.0,  # [E]
            acc_turn_on_bias=milli_g(20.0),  # [D] zero-g offset ±60 mg taken as 3σ
            has_magnetometer=False,  # [D]
            attitude_noise=deg(0.7),  # [E] 0.5–1°
            heading_random_walk=deg(0.1),  # [E] gyro-only heading
        ),
        pressure=PressureSpec(
            model="Bar30-class",
            rate=30.0,  # [D]
            noise=20.0,  # [E]
            resolution=20.0,  # [D] ≈ 2 mm of water
            drift=0.5,  # [E]
        ),
        camera=CameraSpec(
            model="Raspberry Pi Cam V2",  # [P]
            rate=30.0,  # [D] up to 90 fps at 640×480
            pose_noise=0.003,  # [E] 1–5 mm, closer tags
            yaw_noise=deg(0.8),  # [E] 0.3–1°
            dropout_fraction=0.15,  # [E] 5–20 %
            dropout_burst=(0.2, 1.0),  # [E]
            outlier_fraction=0.02,  # [E] 1–2 %
        ),
    ),
    sample_rate=50.0,  # [E]
)
