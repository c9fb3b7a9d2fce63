"""Assembly: a source's signals → checks → one fixed-rate grid → labels → a canonical table.

The steps live in their own modules: the per-signal checks and the span
(:mod:`~dadyn.importers.signal_checks`), the signals on the grid
(:mod:`~dadyn.importers.on_grid`), the labels (:mod:`~dadyn.importers.labels`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import pandas as pd

from dadyn.data.schema import FIN_FREQ_COLUMN, fin_indices, known_columns
from dadyn.importers.errors import Issue, SourceError
from dadyn.importers.labels import derive_labels, heading_frame
from dadyn.importers.mapping import AccelerationSpec, ImportMapping
from dadyn.importers.on_grid import column_report, resample, yaw_against_gyro
from dadyn.importers.report import ColumnReport
from dadyn.importers.resample import make_grid
from dadyn.importers.signal_checks import (
    check_signals,
    cut_warnings,
    recording_span,
    slow_warnings,
)
from dadyn.importers.signals import SourceData

if TYPE_CHECKING:
    from dadyn.robot import RobotDescriptor

__all__ = ["Assembled", "assemble"]


@dataclass(frozen=True)
class Assembled:
    """A canonical table and how it was made."""

    table: pd.DataFrame
    columns: list[ColumnReport]
    warnings: list[str]
    start: float
    """Source time [s since the source's origin] of the table's first row."""


def assemble(
    data: SourceData,
    mapping: ImportMapping,
    accel: AccelerationSpec,
    descriptor: RobotDescriptor | None = None,
) -> Assembled:
    """Check, resample and complete a source's signals into a canonical table.

    Single-sample spikes of sensors are dropped before resampling (a warning names them);
    values beyond the physical ranges of :mod:`dadyn.data.ranges` (those of ``descriptor``'s
    size and fins when it is given) are errors, or warnings for a few rows.

    Returns
    -------
    Assembled
        The canonical table (time from 0 at the mapping's rate), one report row per column,
        the warnings (the reader's first) and the source time of the first row.

    Raises
    ------
    SourceError
        Every problem found: all-NaN or stuck sensors, angles that look like degrees, values
        beyond their physical range, gaps longer than ``max_gap``, signals that do not
        overlap, labels that cannot be had.
    """
    warnings = list(data.warnings)
    rate = mapping.sample_rate
    check_signals(data, mapping, warnings, descriptor)
    start, end = recording_span(data.signals, rate, str(data.path))
    warnings += cut_warnings(data.signals, start, end)
    grid = make_grid(start, end, rate)
    warnings += slow_warnings(data.signals, rate)
    errors: list[Issue] = []
    columns = resample(data, mapping, grid, (start, end), errors)
    if mapping.checks.degrees and (issue := yaw_against_gyro(columns, rate)) is not None:
        errors.append(issue)
    if errors:
        raise SourceError(errors)
    time = grid - grid[0]
    by_name = {s.name: s for s in data.signals}
    derive_labels(by_name, columns, time, mapping, data, accel, errors, warnings)
    if errors:
        raise SourceError(errors)

    values = {name: col.values for name, col in columns.items()}
    heading_frame(values, accel)
    n_fins = max(fin_indices(values) or [1])
    order = [c for c in known_columns(n_fins, per_fin_freq=FIN_FREQ_COLUMN not in values)]
    table = pd.DataFrame({"time": time, **{c: values[c] for c in order if c in values}})
    reports = [column_report(name, columns[name]) for name in order if name in columns]
    return Assembled(table, reports, warnings, float(grid[0]))
