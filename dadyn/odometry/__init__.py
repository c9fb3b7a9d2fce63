"""Fused odometry: an EKF over the estimated body velocity and its variance, the gyro, the
IMU's yaw, depth by pressure and optional position fixes (docs/odometry.md)."""

from dadyn.odometry.checks import OdometryInputError
from dadyn.odometry.config import OdometryConfig, from_descriptor
from dadyn.odometry.filter import Odometry, OdometryFilter, initial_state, run_filter
from dadyn.odometry.runner import (
    NEES_BAND,
    FusedTrack,
    fraction_in_band,
    fuse_table,
    position_nees,
)

__all__ = [
    "NEES_BAND",
    "FusedTrack",
    "Odometry",
    "OdometryConfig",
    "OdometryFilter",
    "OdometryInputError",
    "fraction_in_band",
    "from_descriptor",
    "fuse_table",
    "initial_state",
    "position_nees",
    "run_filter",
]
