"""What a reader hands the import pipeline: one :class:`Signal` per canonical column."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dadyn.data.schema import ColumnRole, column_role
from dadyn.errors import format_loc
from dadyn.importers.checks import Place
from dadyn.importers.report import ColumnKind

if TYPE_CHECKING:
    from dadyn.importers.mapping import ImportMapping

__all__ = ["Signal", "SourceData", "constant_signals", "kind_of", "sha256_of"]


@dataclass
class Signal:
    """One canonical column's source samples, in SI units, before resampling.

    Attributes
    ----------
    name
        The canonical column.
    kind
        How it is resampled (``linear``, ``hold``, ``labels``, ``frames`` or ``constant``).
    time
        (N,) [s] since the source's time origin, strictly increasing.
    values
        (N,) SI values, NaN where the source has none.
    source
        The source in words, for the report (``"gx [deg/s]"``).
    place
        Where the values are, for messages.
    timebase
        Where the time stamps are (a time column, a topic): time gaps are reported there once.
    rows
        (N,) the source row (or message) number of each sample.
    samples_in
        Source rows or messages seen, including those dropped before resampling.
    dropped_in
        Rows dropped before resampling (duplicates, no time stamp, a truncated last line).
    max_gap
        Longest gap bridged [s].
    unit_hint
        How to declare a unit for this column, for "looks like degrees".
    constant
        The value of a ``constant`` column.
    """

    name: str
    kind: ColumnKind
    time: np.ndarray
    values: np.ndarray
    source: str
    place: Place
    timebase: Place
    rows: np.ndarray
    samples_in: int
    dropped_in: int = 0
    max_gap: float = 0.25
    unit_hint: str = ""
    constant: float | None = None


def constant_signals(
    mapping: ImportMapping,
    source: str,
    time: np.ndarray,
    rows: np.ndarray,
    samples_in: int,
    timebase: Place | None = None,
) -> list[Signal]:
    """The mapping's constant columns (``[columns.X] value = ...``) over ``time``.

    ``timebase`` is where the reader's time stamps are (default: the mapping key itself).
    """
    out = []
    for name, spec in mapping.columns.items():
        if spec.value is None:
            continue
        place = Place(source, format_loc(["columns", name]))
        out.append(
            Signal(
                name,
                "constant",
                time,
                np.full(time.size, spec.value),
                spec.describe(),
                place,
                timebase or place,
                rows,
                samples_in,
                constant=spec.value,
            )
        )
    return out


@dataclass
class SourceData:
    """A source read into signals, with what the reader already counted.

    ``time_origin`` is the source clock's time [s] that the signals' times count from.
    """

    path: Path
    format: str
    signals: list[Signal]
    rows_in: int
    duration_in: float
    time_origin: float
    dropped_rows: dict[str, int] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    origin_ns: int | None = None
    """The time origin in integer nanoseconds, for sources timed so (bags)."""


def kind_of(column: str) -> ColumnKind:
    """How a canonical column is resampled, by its role."""
    role = column_role(column)
    if role is ColumnRole.SENSOR:
        return "linear"
    if role in (ColumnRole.FIN, ColumnRole.FREQUENCY):
        return "hold"
    if role is ColumnRole.POSE:
        return "frames"
    return "labels"


def sha256_of(path: Path) -> str:
    """SHA-256 of a file, or of a folder (a ROS 2 bag): its files' relative names and bytes,
    in name order."""
    digest = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for f in files:
        if path.is_dir():
            digest.update(f.relative_to(path).as_posix().encode() + b"\0")
        with f.open("rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
    return digest.hexdigest()
