"""Physical range checks of recording columns, from the robot's descriptor and physics.

One place for every bound, used by ``recordings validate`` and data-folder robots (through
:func:`~dadyn.data.validate.validate_recording`), by the importer (on each source signal,
before resampling) and by a test of the simulator's own output. Bounds:

- ``fin{i}_amp``, ``fin{i}_offset``, ``fin{i}_freq``, ``fin_freq``: the descriptor's
  ``amplitude_range``, ``offset_range`` and ``frequency_range`` widened by
  :data:`FIN_TOLERANCE` of the range's width plus :data:`FIN_TOLERANCE_ABS`; without a
  descriptor, amplitudes and offsets within ±2π (beyond is degrees).
- ``roll``, ``pitch``: within ±π (+ 1e-6); beyond is degrees.
- ``yaw``, ``pose_yaw`` (which may be unwrapped): :func:`degrees_problem`.
- ``pressure``: an absolute water pressure, from :data:`PRESSURE_MIN` (the lowest air
  pressure at a lake at ~2000 m) to ``PRESSURE_MIN + ρ g · MAX_DEPTH`` (sea water at 200 m,
  beyond the depth rating of any robot dadyn models); bar, kPa, psi, gauge pressure and depth
  in metres all fall below it.
- ``gyro_*``, ``wz``, ``true_wz``, ``clean_wz``: ``2π · f_max`` (one revolution per fin
  stroke at the highest fin frequency); a rate in deg/s is 57× its value in rad/s.
- ``vx``, ``vy`` and their diagnostics ``true_vx, true_vy, clean_vx, clean_vy``:
  :data:`MAX_BODY_LENGTHS_PER_S` body lengths per second (fast fish sprint at up to ~10 BL/s,
  fin-paddled robots swim below 1 BL/s); a speed in cm/s is 100× its value in m/s.
- ``acc_*``: ``2π · f_max · v_max``, a speed swinging by its largest value at the highest fin
  frequency (plus ``g`` on a source signal that may still include gravity).

Without a descriptor (a recording whose robot is not installed), the checks that need no
robot: fin frequencies within 0 to :data:`MAX_FIN_FREQUENCY`; fin angles, roll and pitch
within ±2π and ±π; pressure as above, with a guess of the unit it is in (bar, kPa, hPa, a
depth); rates within ``2π ·`` the recording's own highest fin frequency (at least
:data:`MIN_RATE_FREQUENCY`). With or without one: yaw's change against the integral of
``gyro_z`` (:func:`yaw_gyro_ratio`: a yaw in degrees turns 57× faster than the gyro
integrates, a gyro in deg/s integrates 57× faster than the yaw turns) and the time
column's sample rate (:data:`MIN_SAMPLE_RATE` to :data:`MAX_SAMPLE_RATE`: a time in ms or µs
falls outside it) and its gaps (steps over :data:`GAP_STEPS` median steps, a warning).

Fin, angle and pressure bounds are hard: any row beyond is an error. Rates, speeds and
accelerations may be real for a few rows (a collision): more than :data:`ERROR_FRACTION` of the
rows beyond, or any value beyond :data:`HARD_FACTOR` × the bound, is an error; fewer is a
warning with the count. Single-sample spikes (:func:`spike_rows`) are warnings in a
recording and are dropped by the importer before resampling, so that no filter smears them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
from scipy.stats import median_abs_deviation

from dadyn.data.schema import SENSOR_COLUMNS, ColumnRole, column_role, parse_fin_column
from dadyn.errors import Issue

if TYPE_CHECKING:
    import pandas as pd

    from dadyn.robot import RobotDescriptor

__all__ = [
    "DEGREES_JUMP",
    "DEGREES_SPAN",
    "ERROR_FRACTION",
    "FIN_TOLERANCE",
    "FIN_TOLERANCE_ABS",
    "GAP_STEPS",
    "HARD_FACTOR",
    "MAX_BODY_LENGTHS_PER_S",
    "MAX_DEPTH",
    "MAX_FIN_FREQUENCY",
    "MAX_SAMPLE_RATE",
    "MIN_RATE_FREQUENCY",
    "MIN_SAMPLE_RATE",
    "PRESSURE_MIN",
    "SPIKE_COLUMNS",
    "SPIKE_Z",
    "UNIT_RATIO",
    "Bound",
    "Locate",
    "RangeCheck",
    "RangeWarning",
    "bound_of",
    "check_column",
    "check_table",
    "column_bounds",
    "degrees_problem",
    "pressure_unit_guess",
    "rows_text",
    "spike_rows",
    "yaw_gyro_ratio",
]

G0 = 9.80665
SEA_WATER_DENSITY = 1025.0
PRESSURE_MIN = 0.8e5
"""Lowest plausible absolute pressure at the surface [Pa]: air at ~2000 m altitude."""
MAX_DEPTH = 200.0
"""Deepest plausible dive [m] for the pressure bound."""
MAX_BODY_LENGTHS_PER_S = 5.0
"""Fastest plausible speed, in hull lengths per second."""
FIN_TOLERANCE = 0.05
"""Widening of a fin range, as a fraction of its width."""
FIN_TOLERANCE_ABS = 0.01
"""Widening of a fin range on top of :data:`FIN_TOLERANCE` [rad or Hz]."""
ERROR_FRACTION = 0.01
"""Above this fraction of rows beyond a soft bound, the column is an error, not a warning."""
HARD_FACTOR = 10.0
"""A value beyond this many times a soft bound is an error, however few rows there are."""
SPIKE_Z = 50.0
"""Robust z-score (MAD of the first difference) of both steps into and out of a spike."""
SPIKE_COLUMNS: tuple[str, ...] = SENSOR_COLUMNS[1:]
"""Sensor columns searched for single-sample spikes: all but ``time``."""
DEGREES_SPAN = 7.0
"""Largest span [rad] of roll or pitch, and of a yaw step, that radians can show (> 2π)."""
DEGREES_JUMP = 7.0
"""A step of a yaw signal larger than this [rad] is a wrap at ±180°: the yaw is in degrees."""
MAX_FIN_FREQUENCY = 20.0
"""Highest plausible fin frequency [Hz] without a descriptor: fast fish beat their tails at
up to ~20 Hz; fin-paddled robots stay below a few Hz."""
MIN_RATE_FREQUENCY = 1.0
"""Without a descriptor, rates are bounded by ``2π ×`` the recording's highest fin frequency,
but at least this [Hz] (a recording whose fins barely move still turns)."""
MIN_SAMPLE_RATE = 1.0
"""Lowest plausible sample rate [Hz] of a recording's time column."""
MAX_SAMPLE_RATE = 10_000.0
"""Highest plausible sample rate [Hz] of a recording's time column."""
GAP_STEPS = 5.0
"""A time step over this many median steps is a gap (a warning)."""
UNIT_RATIO = 10.0
"""Beyond this ratio of yaw's change to the integral of ``gyro_z`` (or below its inverse),
one of them is in degrees."""
MIN_TURN = 0.05
"""Windows where ``gyro_z`` integrates to less than this [rad] are left out of the ratio."""
MIN_WINDOWS = 10
"""The fewest 1 s windows, turning by :data:`MIN_TURN` or more, that give a ratio."""
_ANGLE_EPS = 1e-6
_RATE_COLUMNS = ("gyro_x", "gyro_y", "gyro_z", "wz", "true_wz", "clean_wz")
_SPEED_COLUMNS = ("vx", "vy", "true_vx", "true_vy", "clean_vx", "clean_vy")


class RangeWarning(UserWarning):
    """A range check's warning about a recording that is read without a list to receive it
    (a few rows beyond a soft bound, single-sample spikes, gaps in time); the CLI prints each
    as one ``warning:`` line."""


@dataclass(frozen=True)
class Bound:
    """The plausible interval of one column, why, and what to do about a value beyond it.

    Attributes
    ----------
    lo, hi
        The interval, in the column's SI unit.
    why
        What the interval is (``"amplitude_range [0, 0.96] of fin 'fl' of robot 'microcat'"``).
    fix
        What to do about values beyond it.
    hard
        Whether any value beyond is an error (else see :data:`ERROR_FRACTION`).
    """

    lo: float
    hi: float
    why: str
    fix: str
    hard: bool = True


@dataclass
class RangeCheck:
    """Errors and warnings of range checks."""

    errors: list[Issue] = field(default_factory=list)
    warnings: list[Issue] = field(default_factory=list)


Locate = Callable[[str, np.ndarray], Issue]
"""Makes the issue for a message and the offending rows (indices into the checked values)."""


def _fin_bound(kind: str, lo: float, hi: float, what: str) -> Bound:
    tol = FIN_TOLERANCE * (hi - lo) + FIN_TOLERANCE_ABS
    unit = "Hz" if kind == "frequency" else "rad"
    fix = (
        "give fin frequencies in Hz, or correct frequency_range in the robot's descriptor"
        if kind == "frequency"
        else f"give fin angles in radians (degrees × π/180), or correct the robot's {kind}_range"
    )
    why = f"{kind}_range [{lo:.4g}, {hi:.4g}] {unit} of {what} (± {tol:.3g} tolerance)"
    return Bound(lo - tol, hi + tol, why, fix)


def _fin_bounds(descriptor: RobotDescriptor) -> dict[str, Bound]:
    out: dict[str, Bound] = {}
    robot = f"robot {descriptor.name!r}"
    for i, fin in enumerate(descriptor.fins, start=1):
        what = f"fin {fin.name!r} of {robot}"
        out[f"fin{i}_amp"] = _fin_bound("amplitude", *fin.amplitude_range, what)
        out[f"fin{i}_offset"] = _fin_bound("offset", *fin.offset_range, what)
        out[f"fin{i}_freq"] = _fin_bound("frequency", *fin.frequency_range, what)
    lo = min(f.frequency_range[0] for f in descriptor.fins)
    hi = max(f.frequency_range[1] for f in descriptor.fins)
    out["fin_freq"] = _fin_bound("frequency", lo, hi, f"the fins of {robot}")
    return out


def _rate_bounds(rate: float, why: str) -> dict[str, Bound]:
    fix = "give angular rates in rad/s (deg/s × π/180)"
    return {c: Bound(-rate, rate, why, fix, False) for c in _RATE_COLUMNS}


def _free_rate_bounds(table: pd.DataFrame) -> dict[str, Bound]:
    """Rate bounds without a descriptor, from the table's own highest fin frequency."""
    f_max = MIN_RATE_FREQUENCY
    for name in map(str, table.columns):
        parsed = parse_fin_column(name)
        if name == "fin_freq" or (parsed is not None and parsed[1] == "freq"):
            values = table[name].to_numpy(dtype=np.float64, na_value=np.nan)
            finite = values[np.isfinite(values)]
            if finite.size:
                f_max = max(f_max, float(finite.max()))
    f_max = min(f_max, MAX_FIN_FREQUENCY)
    why = f"2π × {f_max:g} Hz, one turn per stroke at the recording's highest fin frequency"
    return _rate_bounds(2 * math.pi * f_max, why)


def _size_bounds(descriptor: RobotDescriptor, gravity: bool) -> dict[str, Bound]:
    f_max = max(f.frequency_range[1] for f in descriptor.fins)
    rate = 2 * math.pi * f_max
    speed = MAX_BODY_LENGTHS_PER_S * descriptor.length
    acc = rate * speed + (G0 if gravity else 0.0)
    robot = f"robot {descriptor.name!r}"
    rate_why = f"2π × {f_max:g} Hz, one turn per stroke at {robot}'s highest fin frequency"
    speed_why = f"{MAX_BODY_LENGTHS_PER_S:g} body lengths/s of {robot} ({descriptor.length:g} m)"
    acc_why = f"{MAX_BODY_LENGTHS_PER_S:g} body lengths/s swinging at {f_max:g} Hz"
    if gravity:
        acc_why += " plus g"
    out = _rate_bounds(rate, rate_why)
    for c in _SPEED_COLUMNS:
        out[c] = Bound(-speed, speed, speed_why, "give speeds in m/s (cm/s × 0.01)", False)
    for c in ("acc_x", "acc_y", "acc_z"):
        fix = "give accelerations in m/s² (g × 9.81), with gravity removed"
        out[c] = Bound(-acc, acc, acc_why, fix, False)
    return out


def column_bounds(descriptor: RobotDescriptor | None, *, gravity: bool = False) -> dict[str, Bound]:
    """The :class:`Bound` of every range-checked column (see the module docstring).

    Parameters
    ----------
    descriptor
        The robot; without one, only the bounds that need no robot (angles, pressure).
    gravity
        Allow ``g`` more on accelerations (a source signal that may include gravity).
    """
    turn = math.pi + _ANGLE_EPS
    degrees = "give angles in radians (degrees × π/180)"
    p_max = PRESSURE_MIN + SEA_WATER_DENSITY * G0 * MAX_DEPTH
    out = {
        "roll": Bound(-turn, turn, "±π", degrees),
        "pitch": Bound(-turn, turn, "±π", degrees),
        "pressure": Bound(
            PRESSURE_MIN,
            p_max,
            f"an absolute water pressure, {PRESSURE_MIN:.3g} Pa (surface) to {p_max:.3g} Pa "
            f"({MAX_DEPTH:g} m of sea water)",
            "give absolute pressure in Pa (bar × 1e5, kPa × 1e3, hPa × 100; add the "
            "atmospheric pressure to a gauge pressure; a depth needs convert = "
            '"depth_to_pressure")',
        ),
    }
    if descriptor is None:
        return out | {"fin_freq": _FREE_FREQUENCY}
    return out | _fin_bounds(descriptor) | _size_bounds(descriptor, gravity)


_FREE_FREQUENCY = Bound(
    0.0,
    MAX_FIN_FREQUENCY,
    f"0 to {MAX_FIN_FREQUENCY:g} Hz (no fin strokes faster)",
    "give fin frequencies in Hz (rad/s ÷ 2π), or describe the robot to check its own range",
)


def bound_of(name: str, bounds: dict[str, Bound]) -> Bound | None:
    """The bound of a column: from ``bounds``, else ±2π for a fin angle (beyond is degrees)
    and 0 to :data:`MAX_FIN_FREQUENCY` for a fin frequency."""
    if name in bounds:
        return bounds[name]
    parsed = parse_fin_column(name)
    if parsed is not None and parsed[1] == "freq":
        return _FREE_FREQUENCY
    if parsed is not None:
        return Bound(-2 * math.pi, 2 * math.pi, "±2π", "give angles in radians (degrees × π/180)")
    return None


def rows_text(rows: np.ndarray, n: int) -> str:
    """``3 of 500 rows (rows 7, 9, 12)``, listing the first five."""
    shown = ", ".join(str(int(r)) for r in rows[:5])
    more = ", ..." if rows.size > 5 else ""
    return f"{rows.size} of {n} rows (rows {shown}{more})"


def check_column(
    name: str,
    values: np.ndarray,
    bound: Bound,
    locate: Locate,
    out: RangeCheck,
    *,
    rows: np.ndarray | None = None,
) -> None:
    """Add the issue of ``values`` beyond ``bound`` (NaN is ignored) to ``out``.

    ``rows`` gives the row number shown for each value (default: its index); ``locate`` gets
    the offending indices.
    """
    with np.errstate(invalid="ignore"):
        beyond = np.flatnonzero((values < bound.lo) | (values > bound.hi))
    if beyond.size == 0:
        return
    worst = values[beyond[np.argmax(np.abs(values[beyond]))]]
    n = int(np.isfinite(values).sum())
    shown = beyond if rows is None else rows[beyond]
    text = (
        f"{name} reaches {float(worst):.6g}, beyond {bound.why} in {rows_text(shown, n)}; "
        f"{bound.fix}"
    )
    scale = max(abs(bound.lo), abs(bound.hi))
    error = (
        bound.hard or beyond.size > ERROR_FRACTION * n or abs(float(worst)) > HARD_FACTOR * scale
    )
    if error:
        out.errors.append(locate(text, beyond))
    else:
        out.warnings.append(locate(f"{text} (may be real: a collision?)", beyond))


def _wrap(x: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - x, 2.0 * np.pi)


def spike_rows(values: np.ndarray, *, angle: bool = False) -> np.ndarray:
    """Indices of single-sample spikes: both steps into and out of the sample are beyond
    :data:`SPIKE_Z` robust z-scores, in opposite directions, and its two neighbours differ by
    less than half the smaller step (the sample stands out alone, not a fast swing).

    The z-score of a step is its distance from the median step over the MAD of the steps
    (``scipy.stats.median_abs_deviation``, normal scale). For a held or quantised signal, whose
    steps are mostly 0, the MAD of the non-zero steps is used; NaN samples are left out, and
    ``angle`` steps are wrapped to ±π.
    """
    finite = np.flatnonzero(np.isfinite(values))
    if finite.size < 3:
        return np.empty(0, dtype=np.int64)
    steps = np.diff(values[finite])
    if angle:
        steps = _wrap(steps)
    moving = steps[steps != 0]
    if moving.size < 3:
        return np.empty(0, dtype=np.int64)
    base = steps if moving.size > steps.size / 2 else moving
    centre = float(np.median(base))
    scale = float(median_abs_deviation(base, scale="normal"))
    if not scale > 0:
        return np.empty(0, dtype=np.int64)
    with np.errstate(over="ignore", invalid="ignore"):
        z = (steps - centre) / scale
        skip = steps[:-1] + steps[1:]
        small = np.minimum(np.abs(steps[:-1]), np.abs(steps[1:]))
    into, out_of = z[:-1], z[1:]
    spike = (
        (np.abs(into) > SPIKE_Z)
        & (np.abs(out_of) > SPIKE_Z)
        & (np.sign(into) != np.sign(out_of))
        & (np.abs(skip) < small / 2)
    )
    return finite[np.flatnonzero(spike) + 1]


def degrees_problem(column: str, values: np.ndarray) -> str | None:
    """Why an angle column in radians looks like degrees, or ``None``.

    Roll, pitch, fin amplitudes and offsets: any ``|x| > 2π``, or (roll, pitch) a span over
    7 rad. Yaw and pose yaw, which may be unwrapped: a step over 7 rad between two samples (a
    wrap at ±180°), or a first value beyond ±2π (an estimate starts wrapped).
    """
    role = column_role(column)
    is_fin = role is ColumnRole.FIN and parse_fin_column(column) is not None
    if column not in ("roll", "pitch", "yaw", "pose_yaw") and not is_fin:
        return None
    x = values[np.isfinite(values)]
    if x.size == 0:
        return None
    lo, hi = float(x.min()), float(x.max())
    peak = max(abs(lo), abs(hi))
    if column in ("yaw", "pose_yaw"):
        steps = np.abs(np.diff(x))
        if steps.size and float(steps.max()) > DEGREES_JUMP:
            return f"it jumps by {float(steps.max()):.4g} between two samples (a wrap at ±180°?)"
        if abs(float(x[0])) > 2 * math.pi:
            return f"it starts at {float(x[0]):.4g}, beyond ±2π"
        return None
    if peak > 2 * math.pi:
        return f"values reach {lo if abs(lo) > abs(hi) else hi:.4g} (|{column}| > 2π)"
    if column in ("roll", "pitch") and hi - lo > DEGREES_SPAN:
        return f"values span {lo:.4g} to {hi:.4g} (more than {DEGREES_SPAN:g} rad)"
    return None


def pressure_unit_guess(values: np.ndarray) -> str | None:
    """What a pressure column beyond the absolute water pressure in Pa looks like, from its
    median: a depth or gauge pressure, bar or psi, kPa, hPa or mbar, or Pa without the
    atmosphere; ``None`` above the bound or without finite values."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return None
    m = float(np.median(finite))
    for top, guess in (
        (0.8, "a depth in metres, or a gauge pressure in bar"),
        (22.0, "bar or psi (absolute), or a depth in metres"),
        (80.0, "a depth in metres"),
        (800.0, "kPa (absolute)"),
        (2.2e3, "kPa, or hPa or mbar (absolute)"),
        (2.2e4, "hPa or mbar (absolute)"),
        (PRESSURE_MIN, "a gauge pressure in Pa (without the atmosphere's)"),
    ):
        if m < top:
            return guess
    return None


def yaw_gyro_ratio(yaw: np.ndarray, gyro_z: np.ndarray, rate: float) -> float | None:
    """The median, over 1 s windows, of yaw's change over the integral of ``gyro_z``.

    About 1 when both are in radians; 57 when yaw is in degrees, 1/57 when the gyro is in
    deg/s. Windows where the robot turns by less than :data:`MIN_TURN`, or yaw steps by more
    than :data:`DEGREES_JUMP` (a wrap at ±180°), are left out; ``None`` with fewer than
    :data:`MIN_WINDOWS` windows left (a robot that hardly turns).
    """
    width = max(round(rate), 1)
    if yaw.size <= width:
        return None
    turned = np.cumsum(gyro_z) / rate
    d_gyro = turned[width:] - turned[:-width]
    d_yaw = yaw[width:] - yaw[:-width]
    steps = np.abs(np.diff(yaw))
    wraps = np.convolve(steps > DEGREES_JUMP, np.ones(width), mode="valid")[: d_yaw.size] > 0
    ok = (np.abs(d_gyro) > MIN_TURN) & ~wraps & np.isfinite(d_yaw)
    if ok.sum() < MIN_WINDOWS:
        return None
    return float(np.median(np.abs(d_yaw[ok]) / np.abs(d_gyro[ok])))


def _check_time(time: np.ndarray, source: str, out: RangeCheck) -> float | None:
    """The time column's sample rate (an error outside :data:`MIN_SAMPLE_RATE` to
    :data:`MAX_SAMPLE_RATE`) and its gaps (a warning); the rate, or ``None``."""
    steps = np.diff(time)
    if steps.size == 0 or not np.all(steps > 0):
        return None
    step = float(np.median(steps))
    rate = 1.0 / step
    if not MIN_SAMPLE_RATE <= rate <= MAX_SAMPLE_RATE:
        units = (("milliseconds", 1e3), ("microseconds", 1e6), ("nanoseconds", 1e9))
        unit = next((u for u, f in units if MIN_SAMPLE_RATE <= rate * f <= MAX_SAMPLE_RATE), None)
        hint = f"; it looks like {unit}" if unit is not None and rate < MIN_SAMPLE_RATE else ""
        message = (
            f"time: the median step {step:.6g} s ({rate:.6g} Hz) is outside the "
            f"{MIN_SAMPLE_RATE:g} to {MAX_SAMPLE_RATE:g} Hz that robots record at{hint}; give "
            "time in seconds"
        )
        out.errors.append(Issue(source, None, message, column="time"))
        return None
    gaps = np.flatnonzero(steps > GAP_STEPS * step)
    if gaps.size:
        message = (
            f"time: gaps over {GAP_STEPS:g} time steps (the longest {float(steps[gaps].max()):.3g}"
            f" s) before {rows_text(gaps + 1, time.size)}; the recording may join several "
            "runs: split it at the gaps"
        )
        out.warnings.append(Issue(source, None, message, column="time", row=int(gaps[0]) + 1))
    return rate


def _check_yaw_against_gyro(table: pd.DataFrame, rate: float, source: str, out: RangeCheck) -> None:
    """A yaw in degrees or a gyro in deg/s that no bound caught, told by
    :func:`yaw_gyro_ratio`."""
    if "yaw" not in table.columns or "gyro_z" not in table.columns:
        return
    yaw = table["yaw"].to_numpy(dtype=np.float64, na_value=np.nan)
    if np.all(np.abs(yaw) <= math.pi + _ANGLE_EPS):
        yaw = np.unwrap(yaw)
    gyro_z = table["gyro_z"].to_numpy(dtype=np.float64, na_value=np.nan)
    ratio = yaw_gyro_ratio(yaw, gyro_z, rate)
    if ratio is None:
        return
    if ratio > UNIT_RATIO:
        column = "yaw"
        message = (
            f"yaw turns {ratio:.3g}× faster than gyro_z integrates: yaw looks like degrees; "
            "give angles in radians (degrees × π/180)"
        )
    elif ratio < 1.0 / UNIT_RATIO:
        column = "gyro_z"
        message = (
            f"gyro_z integrates {1.0 / ratio:.3g}× faster than yaw turns: gyro_z looks like "
            "degrees per second; give angular rates in rad/s (deg/s × π/180)"
        )
    else:
        return
    out.errors.append(Issue(source, None, message, column=column))


def check_table(
    table: pd.DataFrame,
    *,
    source: str,
    descriptor: RobotDescriptor | None = None,
) -> RangeCheck:
    """Range, degrees, spike and time checks of a canonical table's numeric columns.

    Parameters
    ----------
    table
        A table that passed :func:`~dadyn.data.validate.validate_table`'s format checks.
    source
        The file, the first part of every message.
    descriptor
        The robot; without one the checks that need no robot (see the module docstring):
        fin frequencies and angles, roll, pitch, yaw, pressure, rates against the table's own
        fin frequency, spikes, yaw against gyro_z, the time column's rate and gaps.

    Returns
    -------
    RangeCheck
        Errors (values no robot of this size makes, degrees, deg/s, bar, time in ms) and
        warnings (a few rows beyond a soft bound, single-sample spikes, gaps in time), each
        naming the column, the first row and the count.
    """
    out = RangeCheck()
    bounds = column_bounds(descriptor)
    if descriptor is None:
        bounds |= _free_rate_bounds(table)
    for name in table.columns:
        name = str(name)
        values = table[name].to_numpy(dtype=np.float64, na_value=np.nan)

        def locate(message: str, rows: np.ndarray, name: str = name) -> Issue:
            return Issue(source, None, message, column=name, row=int(rows[0]))

        if name in ("yaw", "pose_yaw"):
            why = degrees_problem(name, values)
            if why:
                message = f"{name}: {why}: looks like degrees; give angles in radians"
                out.errors.append(Issue(source, None, message, column=name))
        elif (bound := bound_of(name, bounds)) is not None:
            if name == "pressure" and (guess := pressure_unit_guess(values)) is not None:
                bound = replace(bound, fix=f"it looks like {guess}; {bound.fix}")
            check_column(name, values, bound, locate, out)
        if name in SPIKE_COLUMNS:
            spikes = spike_rows(values, angle=name in ("roll", "yaw"))
            if spikes.size:
                message = (
                    f"single-sample spikes (robust z-score of the steps into and out of them "
                    f"> {SPIKE_Z:g}) in {rows_text(spikes, len(values))}; remove them at the "
                    "source, or re-import the log (the importer drops spikes before resampling)"
                )
                out.warnings.append(locate(message, spikes))
    if "time" in table.columns:
        time = table["time"].to_numpy(dtype=np.float64, na_value=np.nan)
        rate = _check_time(time, source, out)
        if rate is not None and not {"yaw", "gyro_z"} & {i.column for i in out.errors}:
            _check_yaw_against_gyro(table, rate, source, out)
    return out
