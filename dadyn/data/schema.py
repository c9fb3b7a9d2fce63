"""The canonical recording's columns, as data.

One row per sample, SI units. Column groups:

- sensors (required): ``time, pressure, roll, pitch, yaw, gyro_x, gyro_y, gyro_z, acc_x, acc_y,
  acc_z``;
- fins (required): ``fin{i}_amp`` and ``fin{i}_offset`` for every fin i = 1..n, numbered without
  gaps (``fin1`` is the first fin, no leading zeros);
- frequency (required, in exactly one of two forms): one shared ``fin_freq`` column, or a
  ``fin{i}_freq`` column for every fin when the fins oscillate at different frequencies. A table
  with both forms, or with neither, is invalid;
- labels (optional, NaN where unknown): ``vx, vy, wz``;
- poses (optional, NaN where no camera frame): ``pose_x, pose_y, pose_yaw``;
- diagnostics (optional, NaN where unknown), never used as labels: ``true_vx, true_vy,
  true_wz``, the true velocity (the simulator's, or a lab's second truth such as a DVL or a
  motion-capture system), and ``clean_vx, clean_vy, clean_wz``, the labels a perfect camera would
  give (the label pipeline run on the noise-free camera track). Runs score every row against
  them where a test recording has them.

Any other column is unknown and makes the table invalid: nothing is silently dropped.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from enum import StrEnum

__all__ = [
    "CLEAN_COLUMNS",
    "DIAGNOSTIC_COLUMNS",
    "FIN_FREQ_COLUMN",
    "LABEL_COLUMNS",
    "POSE_COLUMNS",
    "REFERENCE_COLUMNS",
    "SENSOR_COLUMNS",
    "TRUTH_COLUMNS",
    "UNITS",
    "ColumnRole",
    "column_role",
    "column_unit",
    "count_fins",
    "fin_columns",
    "fin_indices",
    "known_columns",
    "parse_fin_column",
]

SENSOR_COLUMNS: tuple[str, ...] = (
    "time",
    "pressure",
    "roll",
    "pitch",
    "yaw",
    "gyro_x",
    "gyro_y",
    "gyro_z",
    "acc_x",
    "acc_y",
    "acc_z",
)
FIN_FREQ_COLUMN = "fin_freq"
LABEL_COLUMNS: tuple[str, ...] = ("vx", "vy", "wz")
POSE_COLUMNS: tuple[str, ...] = ("pose_x", "pose_y", "pose_yaw")
TRUTH_COLUMNS: tuple[str, ...] = ("true_vx", "true_vy", "true_wz")
CLEAN_COLUMNS: tuple[str, ...] = ("clean_vx", "clean_vy", "clean_wz")
DIAGNOSTIC_COLUMNS: tuple[str, ...] = TRUTH_COLUMNS + CLEAN_COLUMNS
REFERENCE_COLUMNS: dict[str, tuple[str, ...]] = {"clean": CLEAN_COLUMNS, "truth": TRUTH_COLUMNS}
"""The yardsticks besides the labels, by name, and their (vx, vy, wz) columns."""

UNITS: dict[str, str] = {
    "time": "s",
    "pressure": "Pa",
    "roll": "rad",
    "pitch": "rad",
    "yaw": "rad",
    "gyro_x": "rad/s",
    "gyro_y": "rad/s",
    "gyro_z": "rad/s",
    "acc_x": "m/s²",
    "acc_y": "m/s²",
    "acc_z": "m/s²",
    FIN_FREQ_COLUMN: "Hz",
    "vx": "m/s",
    "vy": "m/s",
    "wz": "rad/s",
    "pose_x": "m",
    "pose_y": "m",
    "pose_yaw": "rad",
    "true_vx": "m/s",
    "true_vy": "m/s",
    "true_wz": "rad/s",
    "clean_vx": "m/s",
    "clean_vy": "m/s",
    "clean_wz": "rad/s",
}
"""Units of the fixed-name columns; see :func:`column_unit` for the per-fin ones."""

_FIN_UNITS = {"amp": "rad", "offset": "rad", "freq": "Hz"}
_FIN_RE = re.compile(r"fin([1-9][0-9]*)_(amp|offset|freq)")


class ColumnRole(StrEnum):
    """What a canonical column holds, which decides whether it may hold NaN."""

    SENSOR = "sensor"
    FIN = "fin"
    FREQUENCY = "frequency"
    LABEL = "label"
    POSE = "pose"
    DIAGNOSTIC = "diagnostic"

    @property
    def may_be_nan(self) -> bool:
        """Labels, poses and diagnostics may be NaN; sensors, fins and frequencies never."""
        return self in (ColumnRole.LABEL, ColumnRole.POSE, ColumnRole.DIAGNOSTIC)


_FIXED_ROLES: dict[str, ColumnRole] = {
    **dict.fromkeys(SENSOR_COLUMNS, ColumnRole.SENSOR),
    FIN_FREQ_COLUMN: ColumnRole.FREQUENCY,
    **dict.fromkeys(LABEL_COLUMNS, ColumnRole.LABEL),
    **dict.fromkeys(POSE_COLUMNS, ColumnRole.POSE),
    **dict.fromkeys(DIAGNOSTIC_COLUMNS, ColumnRole.DIAGNOSTIC),
}


def parse_fin_column(name: str) -> tuple[int, str] | None:
    """Split a per-fin column name into its fin index and field.

    Parameters
    ----------
    name
        A column name such as ``"fin2_offset"``.

    Returns
    -------
    tuple[int, str] or None
        ``(2, "offset")`` for ``"fin2_offset"``; ``None`` for anything that is not
        ``fin{i}_amp``, ``fin{i}_offset`` or ``fin{i}_freq`` with i ≥ 1 and no leading zero.
    """
    match = _FIN_RE.fullmatch(name)
    if match is None:
        return None
    return int(match.group(1)), match.group(2)


def column_role(name: str) -> ColumnRole | None:
    """The role of a canonical column, or ``None`` for an unknown column."""
    role = _FIXED_ROLES.get(name)
    if role is not None:
        return role
    parsed = parse_fin_column(name)
    if parsed is None:
        return None
    return ColumnRole.FREQUENCY if parsed[1] == "freq" else ColumnRole.FIN


def column_unit(name: str) -> str:
    """The SI unit of a canonical column.

    Raises
    ------
    KeyError
        ``name`` is not a canonical column.
    """
    if name in UNITS:
        return UNITS[name]
    parsed = parse_fin_column(name)
    if parsed is None:
        raise KeyError(f"unknown column {name!r}")
    return _FIN_UNITS[parsed[1]]


def fin_columns(n_fins: int, *, per_fin_freq: bool = False) -> list[str]:
    """The fin and frequency columns of a robot with ``n_fins`` fins, in canonical order.

    Parameters
    ----------
    n_fins
        Number of fins (≥ 1).
    per_fin_freq
        Give each fin its own ``fin{i}_freq`` column instead of the shared ``fin_freq``.

    Returns
    -------
    list[str]
        ``fin1_amp, fin1_offset, ..., fin{n}_amp, fin{n}_offset, fin_freq``; with
        ``per_fin_freq`` each fin's ``fin{i}_freq`` follows its offset instead.
    """
    if n_fins < 1:
        raise ValueError(f"n_fins must be at least 1, got {n_fins}")
    columns: list[str] = []
    for i in range(1, n_fins + 1):
        columns += [f"fin{i}_amp", f"fin{i}_offset"]
        if per_fin_freq:
            columns.append(f"fin{i}_freq")
    if not per_fin_freq:
        columns.append(FIN_FREQ_COLUMN)
    return columns


def known_columns(n_fins: int, *, per_fin_freq: bool = False) -> list[str]:
    """Every canonical column of a robot with ``n_fins`` fins, required ones first."""
    return [
        *SENSOR_COLUMNS,
        *fin_columns(n_fins, per_fin_freq=per_fin_freq),
        *LABEL_COLUMNS,
        *POSE_COLUMNS,
        *DIAGNOSTIC_COLUMNS,
    ]


def fin_indices(columns: Iterable[str]) -> list[int]:
    """The sorted distinct fin indices named by ``fin{i}_amp/offset/freq`` columns."""
    found = {parsed[0] for c in columns if (parsed := parse_fin_column(str(c))) is not None}
    return sorted(found)


def count_fins(columns: Iterable[str]) -> int:
    """The number of fins a table's columns describe: the highest fin index (0 if none).

    Fins are numbered 1..n without gaps, so a table with ``fin4_*`` columns describes four
    fins even if some of fin 1..3's columns are missing (validation reports those).
    """
    indices = fin_indices(columns)
    return indices[-1] if indices else 0
