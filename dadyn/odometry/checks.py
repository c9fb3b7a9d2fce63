"""Bad input to the fused-odometry filter: one line each, naming the log and the column.

The filter refuses what would make its track silently wrong or NaN: a time base that jumps
or goes back, a gyro sample that is not finite, a variance that is zero, negative or NaN
where a velocity is given, a pressure channel whose depth comes out above the surface (gauge
pressure, or depth positive up), a position fix outside the log's time.
"""

from __future__ import annotations

import numpy as np

from dadyn.errors import DadynError, Issue

JUMP_FACTOR = 1.5
"""A time step longer than this many median steps (or not positive) is a jump."""


class OdometryInputError(DadynError):
    """Input the fused-odometry filter cannot use (which log, which column, which row)."""


def _refuse(log: str, column: str, row: int | None, message: str) -> OdometryInputError:
    return OdometryInputError(Issue(log, None, message, column=column, row=row))


def check_time(log: str, time: np.ndarray) -> None:
    """Refuse a time base that does not increase at a steady step."""
    if len(time) < 2:
        raise _refuse(log, "time", None, f"{len(time)} sample(s): the filter needs two or more")
    dt = np.diff(time)
    finite = np.isfinite(dt)
    step = float(np.median(dt[finite])) if finite.any() else float("nan")
    bad = np.flatnonzero(~finite | (dt <= 0) | (dt > JUMP_FACTOR * step))
    if len(bad):
        i = int(bad[0])
        raise _refuse(
            log,
            "time",
            i + 1,
            f"the IMU time base jumps from {time[i]:g} to {time[i + 1]:g} s (the log's step "
            f"is {step:g} s): split the log at the jump or resample it",
        )


def check_finite(log: str, column: str, values: np.ndarray) -> None:
    """Refuse a non-finite sample of a channel the filter propagates with at every sample."""
    bad = np.flatnonzero(~np.isfinite(values))
    if len(bad):
        raise _refuse(
            log,
            column,
            int(bad[0]),
            f"{values[bad[0]]} is not finite ({len(bad)} such samples): the filter propagates "
            "with every sample; fill the gaps (e.g. dadyn import's resampling) first",
        )


def check_variance(log: str, column: str, variance: np.ndarray, given: np.ndarray) -> None:
    """Refuse a variance that is not finite and positive where its velocity is ``given``."""
    bad = np.flatnonzero(given & ~(np.isfinite(variance) & (variance > 0)))
    if len(bad):
        raise _refuse(
            log,
            column,
            int(bad[0]),
            f"variance {variance[bad[0]]} beside a velocity estimate: it must be finite and "
            "> 0; leave the column out to use the fixed velocity_std",
        )


def check_depth(log: str, column: str, depth: np.ndarray, tolerance: float) -> None:
    """Refuse a depth channel whose median lies above the surface by more than ``tolerance``."""
    finite = depth[np.isfinite(depth)]
    if len(finite) and float(np.median(finite)) < -tolerance:
        raise _refuse(
            log,
            column,
            None,
            f"gives a median depth of {float(np.median(finite)):.3g} m, above the surface: "
            "the filter reads absolute pressure [Pa] (depth positive down); convert gauge "
            "pressure or flip the sign",
        )


def check_fixes(log: str, fix_time: np.ndarray, time: np.ndarray) -> None:
    """Refuse a position fix whose time stamp lies outside ``time``'s span."""
    bad = np.flatnonzero(~np.isfinite(fix_time) | (fix_time < time[0]) | (fix_time > time[-1]))
    if len(bad):
        raise _refuse(
            log,
            "fix_time",
            int(bad[0]),
            f"position fix at {fix_time[bad[0]]:g} s lies outside the log's time "
            f"({time[0]:g}–{time[-1]:g} s): give fixes inside the log",
        )
