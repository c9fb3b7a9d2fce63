"""The import pipeline: signals → checks → one fixed-rate grid → labels → canonical recording.

:func:`import_log` reads a CSV, Parquet or bag with a mapping, writes the recording (atomic,
no overwrite without ``force``), its sidecar (provenance: the source file and its SHA-256, the
mapping and its SHA-256) and the import report ``<recording>.import.json``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import pandas as pd

from dadyn.atomic import atomic_write_text, exists_error
from dadyn.data.fused_labels import FUSED_INPUTS, labels_from_table
from dadyn.data.io import sidecar_path, write_recording
from dadyn.data.label_mode import LabelMode
from dadyn.data.ranges import (
    SPIKE_COLUMNS,
    SPIKE_Z,
    UNIT_RATIO,
    Bound,
    RangeCheck,
    bound_of,
    check_column,
    column_bounds,
    rows_text,
    spike_rows,
    yaw_gyro_ratio,
)
from dadyn.data.recording import Recording, RecordingMeta, Split
from dadyn.data.schema import (
    FIN_FREQ_COLUMN,
    LABEL_COLUMNS,
    POSE_COLUMNS,
    SENSOR_COLUMNS,
    count_fins,
    fin_indices,
    known_columns,
)
from dadyn.folder_robot import ROBOT_FILE, folder_robot, resolve_robot
from dadyn.importers.checks import degrees_problem, longest_run
from dadyn.importers.errors import Issue, MappingError, SourceError
from dadyn.importers.mapping import AccelerationSpec, ImportMapping, SourceKind, load_mapping
from dadyn.importers.report import ColumnReport, ImportReport, report_path
from dadyn.importers.resample import Counts, hold, linear, make_grid, place_frames
from dadyn.importers.rosbag import read_rosbag
from dadyn.importers.signals import Signal, SourceData, sha256_of
from dadyn.importers.tabular import read_tabular

if TYPE_CHECKING:
    from dadyn.robot import RobotDescriptor

__all__ = [
    "FORMATS",
    "Assembled",
    "ImportResult",
    "InputFormat",
    "InputKind",
    "assemble",
    "import_log",
    "input_format",
    "read_source",
]

InputKind = str
"""An input format's name: a key of :data:`FORMATS`."""
_WRAPPED = ("roll", "yaw")
_CUT_WARN = 0.5
_MIN_STUCK_SAMPLES = 10


@dataclass(frozen=True)
class ImportResult:
    """What :func:`import_log` wrote."""

    recording: Recording
    path: Path
    report: ImportReport
    report_path: Path


@dataclass
class _Column:
    values: np.ndarray
    counts: Counts
    signal: Signal | None
    kind: str
    source: str


def _wrap(x: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - x, 2.0 * np.pi)


def _span_text(s: Signal) -> str:
    t = s.time[np.isfinite(s.values)]
    return f"{s.name} {t[0]:.3f}–{t[-1]:.3f} s" if t.size else f"{s.name} (no values)"


def _drop_spikes(s: Signal, warnings: list[str]) -> None:
    """Set a sensor's single-sample spikes to NaN before resampling, so that no filter
    smears them over the rows around; the warning names the source rows."""
    if s.kind != "linear" or s.name not in SPIKE_COLUMNS:
        return
    spikes = spike_rows(s.values, angle=s.name in _WRAPPED)
    if spikes.size == 0:
        return
    rows = s.rows[spikes]
    worst = s.values[spikes[np.argmax(np.abs(s.values[spikes]))]]
    where = s.place.issue("", int(rows[0])).where
    warnings.append(
        f"{where}: {s.name}: {rows_text(rows, s.values.size)} dropped as single-sample spikes "
        f"(robust z-score of the steps into and out of them > {SPIKE_Z:g}; worst "
        f"{float(worst):.6g} in SI units) before resampling, and interpolated over; check the "
        "sensor or its logger"
    )
    s.values = s.values.copy()
    s.values[spikes] = np.nan


def _check_ranges(
    s: Signal, bounds: dict[str, Bound], errors: list[Issue], warnings: list[str]
) -> None:
    """The physical range of a signal's SI values (:mod:`dadyn.data.ranges`), at source rows."""
    bound = bound_of(s.name, bounds)
    if bound is None:
        return
    found = RangeCheck()

    def locate(message: str, idx: np.ndarray) -> Issue:
        hint = f" ({s.unit_hint})" if s.unit_hint else ""
        return s.place.issue(f"{message}{hint}", int(s.rows[idx[0]]))

    check_column(s.name, s.values, bound, locate, found, rows=s.rows)
    errors += found.errors
    warnings += [f"{w.where}: {w.message}" for w in found.warnings]


def _check_signal(
    s: Signal,
    mapping: ImportMapping,
    bounds: dict[str, Bound],
    errors: list[Issue],
    warnings: list[str],
) -> None:
    """All-NaN and stuck sensors, spikes (dropped), angles that look like degrees, and values
    beyond their physical range."""
    finite = np.isfinite(s.values)
    if s.kind in ("linear", "hold") and not finite.any():
        errors.append(s.place.issue(f"all {s.values.size} values are missing (NaN)"))
        return
    _drop_spikes(s, warnings)
    why = degrees_problem(s.name, s.values) if mapping.checks.degrees else None
    if why:
        errors.append(s.place.issue(f"{s.name}: {why}: looks like degrees; {s.unit_hint}"))
    else:
        _check_ranges(s, bounds, errors, warnings)
    if s.kind != "linear" or s.name not in SENSOR_COLUMNS:
        return
    finite = np.isfinite(s.values)
    values, times, rows = s.values[finite], s.time[finite], s.rows[finite]
    start, length = longest_run(values)
    if length == values.size and length >= _MIN_STUCK_SAMPLES:
        errors.append(
            s.place.issue(
                f"{s.name} is stuck at {float(values[0]):.6g}: all {length} samples have this "
                "one value (a dead sensor?); if the robot has no such sensor, map a constant "
                f"([columns.{s.name}] value = ...)"
            )
        )
    elif length > 1:
        seconds = float(times[start + length - 1] - times[start])
        if seconds >= mapping.checks.stuck_seconds:
            where = s.place.rows(int(rows[start]), int(rows[start + length - 1]))
            warnings.append(
                f"{s.place.what}: {s.name} is stuck at {float(values[start]):.6g} for "
                f"{seconds:.3g} s at {where}"
            )


def _yaw_against_gyro(columns: dict[str, _Column], rate: float) -> Issue | None:
    """Yaw in degrees or gyro_z in deg/s, told by :func:`dadyn.data.ranges.yaw_gyro_ratio`
    on the resampled signals."""
    yaw, gz = columns.get("yaw"), columns.get("gyro_z")
    if yaw is None or gz is None or yaw.signal is None or gz.signal is None:
        return None
    if yaw.kind == "constant" or gz.kind == "constant":
        return None
    ratio = yaw_gyro_ratio(yaw.values, gz.values, rate)
    if ratio is None:
        return None
    if ratio > UNIT_RATIO:
        s, unit = yaw.signal, "deg"
        what = f"yaw turns {ratio:.3g}× faster than gyro_z integrates"
    elif ratio < 1.0 / UNIT_RATIO:
        s, unit = gz.signal, "deg/s"
        what = f"gyro_z integrates {1.0 / ratio:.3g}× faster than yaw turns"
    else:
        return None
    hint = f"; {s.unit_hint.replace('deg', unit)}" if s.unit_hint else ""
    words = "degrees" if unit == "deg" else "degrees per second"
    return s.place.issue(f"{what}: {s.name} looks like {words}{hint}")


def _gap_issue(s: Signal, gap_a: int, gap_b: int, seconds: float) -> Issue:
    t = s.time
    if gap_b - gap_a > 1:
        first, last = int(s.rows[gap_a + 1]), int(s.rows[gap_b - 1])
        return s.place.issue(
            f"{gap_b - gap_a - 1} missing values in a row (t = {t[gap_a + 1]:.3f}–"
            f"{t[gap_b - 1]:.3f} s): a gap of {seconds:.3g} s, longer than max_gap = "
            f"{s.max_gap:g} s; raise max_gap to bridge it, or cut the log there",
            first,
            last,
        )
    a, b = int(s.rows[gap_a]), int(s.rows[gap_b])
    return s.timebase.issue(
        f"time jumps from {t[gap_a]:.3f} to {t[gap_b]:.3f} s between "
        f"{s.timebase.rows(a)} and {s.timebase.rows(b)}: a gap of {seconds:.3g} s, longer than "
        f"max_gap = {s.max_gap:g} s; raise max_gap to bridge it, or cut the log there"
    )


def _span(signals: list[Signal], rate: float, source: str) -> tuple[float, float]:
    timed = [s for s in signals if s.kind in ("linear", "hold") and np.isfinite(s.values).any()]
    firsts = {s.name: float(s.time[np.isfinite(s.values)][0]) for s in timed}
    lasts = {s.name: float(s.time[np.isfinite(s.values)][-1]) for s in timed if s.kind == "linear"}
    if not lasts:
        raise SourceError(
            Issue(source, None, "no sensor comes from the log (all are constants): nothing to time")
        )
    start, end = max(firsts.values()), min(lasts.values())
    if end - start < 1.0 / rate:
        spans = ", ".join(_span_text(s) for s in timed)
        raise SourceError(
            Issue(source, None, f"the mapped signals do not overlap in time: {spans}")
        )
    return start, end


def _cut_warnings(signals: list[Signal], start: float, end: float) -> list[str]:
    timed = [s for s in signals if s.kind == "linear" and np.isfinite(s.values).any()]
    out = []
    first = min(float(s.time[np.isfinite(s.values)][0]) for s in timed)
    last = max(float(s.time[np.isfinite(s.values)][-1]) for s in timed)
    if start - first > _CUT_WARN:
        who = max(
            (s for s in signals if s.kind in ("linear", "hold") and np.isfinite(s.values).any()),
            key=lambda s: s.time[np.isfinite(s.values)][0],
        )
        out.append(
            f"the recording starts at t = {start:.3f} s, when {who.name} ({who.source}) starts: "
            f"the first {start - first:.3g} s of the other signals are cut"
        )
    if last - end > _CUT_WARN:
        who = min(timed, key=lambda s: s.time[np.isfinite(s.values)][-1])
        out.append(
            f"the recording ends at t = {end:.3f} s, when {who.name} ({who.source}) ends: "
            f"the last {last - end:.3g} s of the other signals are cut"
        )
    return out


def _heading_frame(table: dict[str, np.ndarray], accel: AccelerationSpec) -> None:
    fx, fy, fz = table["acc_x"], table["acc_y"], table["acc_z"]
    if accel.frame == "body":
        cr, sr = np.cos(table["roll"]), np.sin(table["roll"])
        cp, sp = np.cos(table["pitch"]), np.sin(table["pitch"])
        fx, fy, fz = (
            cp * fx + sp * sr * fy + sp * cr * fz,
            cr * fy - sr * fz,
            -sp * fx + cp * sr * fy + cp * cr * fz,
        )
    if accel.gravity == "included":
        fz = fz - accel.g
    table["acc_x"], table["acc_y"], table["acc_z"] = fx, fy, fz


def _label_inputs(
    columns: dict[str, _Column], time: np.ndarray, fused: bool, accel: AccelerationSpec
) -> pd.DataFrame:
    """What :func:`~dadyn.data.fused_labels.labels_from_table` reads: time, poses and, for
    fused labels, the IMU columns with the accelerations in the canonical heading frame."""
    table = {"time": time, **{c: columns[c].values for c in POSE_COLUMNS}}
    if fused:
        imu = {c: columns[c].values for c in ("roll", "pitch", "acc_x", "acc_y", "acc_z")}
        _heading_frame(imu, accel)
        table |= {c: imu[c] if c in imu else columns[c].values for c in FUSED_INPUTS}
    return pd.DataFrame(table)


def _labels(
    by_name: dict[str, Signal],
    columns: dict[str, _Column],
    time: np.ndarray,
    mapping: ImportMapping,
    data: SourceData,
    accel: AccelerationSpec,
    errors: list[Issue],
    warnings: list[str],
) -> None:
    spec = mapping.labels
    source = str(data.path)
    mapped = [by_name[c] for c in LABEL_COLUMNS if c in by_name]
    have_poses = all(c in columns for c in POSE_COLUMNS)
    where = ", ".join(s.place.what for s in mapped)
    if mapped and not any(np.isfinite(s.values).any() for s in mapped):
        if have_poses and spec.from_poses:
            warnings.append(f"{where}: the labels are all NaN; derived from the poses instead")
            for c in LABEL_COLUMNS:
                columns.pop(c, None)
        else:
            advice = (
                "map pose_x, pose_y and pose_yaw to derive them"
                if not have_poses
                else "set [labels] from_poses = true to derive them from the poses"
            )
            message = (
                f"the labels are all NaN; {advice}, or set [labels] required = false to import "
                "without labels"
            )
            if spec.required:
                errors.append(Issue(source, where, message))
            else:
                warnings.append(f"{where}: the labels are all NaN")
            return
    elif mapped:
        if spec.mode == "fused":
            warnings.append(
                f"{where}: the labels are mapped, so they are kept; [labels] mode = fused (or "
                "--labels fused) derives labels only when vx, vy and wz are not mapped"
            )
        return
    if not (have_poses and spec.from_poses):
        message = (
            "no labels: map vx, vy and wz, or pose_x, pose_y and pose_yaw (labels are derived "
            "from poses)"
        )
        if spec.required:
            errors.append(Issue(source, None, f"{message}, or set [labels] required = false"))
        else:
            warnings.append(message)
        return
    frames = int(np.isfinite(columns["pose_x"].values).sum())
    fused = spec.mode == "fused"
    what = "labels fused from poses and IMU" if fused else "labels from poses"
    try:
        derived = labels_from_table(_label_inputs(columns, time, fused, accel), **spec.params())
    except ValueError as exc:
        errors.append(Issue(source, what, str(exc)))
        return
    if derived.isna().all().all():
        message = (
            f"the labels derived from the poses are all NaN: {frames} frames on "
            f"{time.size} rows are too few or too sparse (gaps over [labels] max_gap = "
            f"{spec.max_gap:g} s are not bridged)"
        )
        if spec.required:
            errors.append(Issue(source, what, message))
            return
        warnings.append(message)
    inputs = ", ".join((*POSE_COLUMNS, *(FUSED_INPUTS if fused else ())))
    for c in LABEL_COLUMNS:
        values = derived[c].to_numpy()
        n_nan = int(np.isnan(values).sum())
        counts = Counts(interpolated=values.size - n_nan, nan=n_nan)
        columns[c] = _Column(values, counts, None, "derived", inputs)


@dataclass(frozen=True)
class Assembled:
    """A canonical table and how it was made."""

    table: pd.DataFrame
    columns: list[ColumnReport]
    warnings: list[str]
    start: float
    """Source time [s since the source's origin] of the table's first row."""


def _check_signals(
    data: SourceData,
    mapping: ImportMapping,
    warnings: list[str],
    descriptor: RobotDescriptor | None,
) -> None:
    errors: list[Issue] = []
    bounds = column_bounds(descriptor, gravity=True)
    for s in data.signals:
        if s.kind != "constant":
            _check_signal(s, mapping, bounds, errors, warnings)
        else:
            _check_ranges(s, bounds, errors, warnings)
    if errors:
        raise SourceError(errors)


def _slow_warnings(signals: list[Signal], rate: float) -> list[str]:
    out = []
    for s in signals:
        slow = _rate_in(s) if s.kind == "linear" else None
        if slow is not None and slow < 0.95 * rate:
            out.append(
                f"{s.place.what}: {s.name} is sampled at {slow:.4g} Hz, below the output rate "
                f"{rate:g} Hz: upsampled by linear interpolation"
            )
    return out


def _linear_column(
    s: Signal,
    mapping: ImportMapping,
    grid: np.ndarray,
    span: tuple[float, float],
    errors: list[Issue],
) -> _Column:
    """Interpolate a sensor or label signal (angles unwrapped first); gaps over its ``max_gap``
    inside ``span`` are errors for sensors, NaN for labels."""
    values = s.values
    wrapped = s.name in _WRAPPED and np.nanmax(np.abs(values)) <= math.pi + 1e-6
    if s.name in _WRAPPED:
        finite = np.isfinite(values)
        values = values.copy()
        values[finite] = np.unwrap(values[finite])
    label = s.kind == "labels"
    out, counts, gaps = linear(
        s.time,
        values,
        grid,
        max_gap=mapping.labels.max_gap if label else s.max_gap,
        rate=mapping.sample_rate,
        anti_alias=mapping.anti_alias,
        nan_over_gaps=label,
    )
    if not label:
        tol = 1e-9
        start, end = span
        errors += [
            _gap_issue(s, g.a, g.b, g.seconds)
            for g in gaps
            if s.time[g.b] > start + tol and s.time[g.a] < end - tol
        ]
    return _Column(_wrap(out) if wrapped else out, counts, s, s.kind, s.source)


def _resample(
    data: SourceData,
    mapping: ImportMapping,
    grid: np.ndarray,
    span: tuple[float, float],
    errors: list[Issue],
) -> dict[str, _Column]:
    """Every signal on the grid: constants repeated, sensors interpolated, commands held,
    poses placed frame by frame."""
    columns: dict[str, _Column] = {}
    for s in data.signals:
        if s.kind == "constant":
            values = np.full(grid.size, s.constant)
            columns[s.name] = _Column(values, Counts(exact=grid.size), s, "constant", s.source)
        elif s.kind in ("linear", "labels"):
            columns[s.name] = _linear_column(s, mapping, grid, span, errors)
        elif s.kind == "hold":
            out, counts = hold(s.time, s.values, grid)
            columns[s.name] = _Column(out, counts, s, "hold", s.source)
    by_name = {s.name: s for s in data.signals}
    poses = [by_name[c] for c in POSE_COLUMNS if c in by_name]
    if poses and any(p.time is not poses[0].time for p in poses):
        raise SourceError(
            Issue(
                str(data.path),
                ", ".join(p.place.what for p in poses),
                "pose_x, pose_y and pose_yaw must come from one time base (one file or topic)",
            )
        )
    if poses:
        frames = np.column_stack([p.values for p in poses])
        placed, counts, _ = place_frames(poses[0].time, frames, grid, mapping.sample_rate)
        for j, p in enumerate(poses):
            columns[p.name] = _Column(placed[:, j], counts, p, "frames", p.source)
    return columns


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
        beyond their physical range, gaps
        longer than ``max_gap``, signals that do not overlap, labels that cannot be had.
    """
    warnings = list(data.warnings)
    rate = mapping.sample_rate
    _check_signals(data, mapping, warnings, descriptor)
    start, end = _span(data.signals, rate, str(data.path))
    warnings += _cut_warnings(data.signals, start, end)
    grid = make_grid(start, end, rate)
    warnings += _slow_warnings(data.signals, rate)
    errors: list[Issue] = []
    columns = _resample(data, mapping, grid, (start, end), errors)
    if mapping.checks.degrees and (issue := _yaw_against_gyro(columns, rate)) is not None:
        errors.append(issue)
    if errors:
        raise SourceError(errors)
    time = grid - grid[0]
    by_name = {s.name: s for s in data.signals}
    _labels(by_name, columns, time, mapping, data, accel, errors, warnings)
    if errors:
        raise SourceError(errors)

    values = {name: col.values for name, col in columns.items()}
    _heading_frame(values, accel)
    n_fins = max(fin_indices(values) or [1])
    order = [c for c in known_columns(n_fins, per_fin_freq=FIN_FREQ_COLUMN not in values)]
    table = pd.DataFrame({"time": time, **{c: values[c] for c in order if c in values}})
    reports = [_column_report(name, columns[name]) for name in order if name in columns]
    return Assembled(table, reports, warnings, float(grid[0]))


def _rate_in(s: Signal) -> float | None:
    t = s.time[np.isfinite(s.values)]
    steps = np.diff(t)
    steps = steps[steps > 0]
    return float(1.0 / np.median(steps)) if steps.size else None


def _column_report(name: str, col: _Column) -> ColumnReport:
    s, c = col.signal, col.counts
    constant = col.kind in ("constant", "derived") or s is None
    return ColumnReport(
        column=name,
        source=col.source,
        kind=col.kind,  # type: ignore[arg-type]
        rate_in=None if constant else _rate_in(s),
        samples_in=0 if constant else s.samples_in,
        missing_in=0 if constant else int((~np.isfinite(s.values)).sum()),
        dropped=0 if constant else s.dropped_in + c.dropped,
        exact=c.exact,
        interpolated=c.interpolated,
        filled=c.filled,
        nan_out=c.nan,
    )


Reader = Callable[[Path, ImportMapping], SourceData]
"""Reads a log into signals with a mapping."""


@dataclass(frozen=True)
class InputFormat:
    """One input format: its reader, the mapping it takes, and what ``dadyn import`` says."""

    read: Reader
    mapping_kind: SourceKind
    help: str
    argument: str = "INPUT"
    argument_help: str = "The log to import."


def _read_csv(path: Path, mapping: ImportMapping) -> SourceData:
    return read_tabular(path, "csv", mapping)


def _read_parquet(path: Path, mapping: ImportMapping) -> SourceData:
    return read_tabular(path, "parquet", mapping)


FORMATS: dict[str, InputFormat] = {
    "csv": InputFormat(_read_csv, "tabular", "Import a CSV log."),
    "parquet": InputFormat(_read_parquet, "tabular", "Import a Parquet log."),
    "rosbag": InputFormat(
        read_rosbag,
        "rosbag",
        "Import a ROS 1 or ROS 2 bag, or a bare MCAP file.",
        "BAG",
        "A ROS 1 .bag file, a ROS 2 bag folder, or a bare .mcap file.",
    ),
    "mcap": InputFormat(
        read_rosbag,
        "rosbag",
        "Import a bare MCAP file of ROS 2 messages (Foxglove, the mcap CLI, any logger).",
        "MCAP",
        "An .mcap file (with or without a ROS 2 bag's metadata.yaml beside it).",
    ),
}
"""Input format name → how it is read; ``dadyn import <name>`` exists for each."""


def input_format(kind: InputKind, source: Path | str) -> InputFormat:
    """The entry of :data:`FORMATS` named ``kind``.

    Raises
    ------
    SourceError
        No such format; the message lists the known ones.
    """
    fmt = FORMATS.get(kind)
    if fmt is None:
        known = ", ".join(sorted(FORMATS))
        raise SourceError(
            Issue(str(source), None, f"unknown input format {kind!r}; the known ones: {known}")
        )
    return fmt


def read_source(kind: InputKind, path: Path, mapping: ImportMapping) -> SourceData:
    """Read ``path`` as the format ``kind`` (a key of :data:`FORMATS`) into signals."""
    return input_format(kind, path).read(path, mapping)


def _acceleration(mapping: ImportMapping, kind: SourceKind) -> AccelerationSpec:
    bag = mapping.rosbag
    if kind == "rosbag" and bag is not None and bag.imu is not None:
        return AccelerationSpec(gravity=bag.imu.gravity, frame="body", g=bag.imu.g)
    return mapping.acceleration


def _check_descriptor(
    mapping: ImportMapping,
    kind: SourceKind,
    descriptor: RobotDescriptor,
    where: str,
    source: str,
) -> None:
    issues = []
    if abs(mapping.sample_rate / descriptor.sample_rate - 1.0) > 0.01:
        issues.append(
            Issue(
                source,
                "sample_rate",
                f"{mapping.sample_rate:g} Hz, robot {descriptor.name!r} ({where}) records at "
                f"{descriptor.sample_rate:g} Hz",
            )
        )
    n = count_fins(mapping.outputs(kind))
    if n != descriptor.n_fins:
        issues.append(
            Issue(
                source,
                None,
                f"the mapping gives {n} fin(s), robot {descriptor.name!r} ({where}) has "
                f"{descriptor.n_fins}",
            )
        )
    if issues:
        raise MappingError(issues)


def _robot(
    robot: str | None, mapping: ImportMapping, out_dir: Path, source: str
) -> tuple[str, RobotDescriptor | None, str]:
    """The robot name for the sidecar, its descriptor if known, and where it comes from.

    ``out_dir`` with ``robot.toml`` is a data-folder robot; otherwise a name that an installed
    robot plugin has is that plugin (a plugin that fails to load raises its
    :class:`~dadyn.registry.PluginError`), and any other name is only written down.
    """
    from dadyn.registry import registry

    toml = out_dir / ROBOT_FILE
    folder = folder_robot(out_dir)
    if folder is not None:
        descriptor = folder.descriptor()
        for given, flag in ((robot, "--robot"), (mapping.robot, "the mapping's robot")):
            if given is not None and given != descriptor.name:
                raise MappingError(
                    Issue(
                        source,
                        "robot",
                        f"{flag} is {given!r}, but {toml} describes robot {descriptor.name!r}",
                    )
                )
        return descriptor.name, descriptor, str(toml)
    name = robot or mapping.robot or out_dir.resolve().name
    if name in registry("robots").names():
        return name, resolve_robot(name).descriptor(), "plugin"
    return name, None, ""


def _target(
    source: Path, recording_id: str | None, out_dir: Path, table_format: str, force: bool
) -> tuple[str, Path, Path]:
    """The recording id, table path and report path; refuse to overwrite without ``force``."""
    rid = recording_id or (source.name if source.is_dir() else source.stem)
    if not rid.strip() or "/" in rid or "\\" in rid or rid.startswith("."):
        raise SourceError(
            Issue(str(source), None, f"recording id {rid!r} cannot be a file name; pass one")
        )
    target = out_dir / f"{rid}.{table_format}"
    report_file = report_path(target)
    if not force:
        taken = [p for p in (target, sidecar_path(target), report_file) if p.exists()]
        if taken:
            raise exists_error(*taken)
    return rid, target, report_file


def _provenance(
    kind: InputKind, source: Path, sha: str, mapping: Path, data: SourceData, start: float
) -> dict[str, Any]:
    from dadyn import __version__

    provenance: dict[str, Any] = {
        "importer": f"dadyn.importers ({kind})",
        "dadyn_version": __version__,
        "source": str(source.resolve()),
        "source_format": data.format,
        "source_sha256": sha,
        "mapping": str(mapping.resolve()),
        "mapping_sha256": sha256_of(mapping),
        "time_origin": data.time_origin + start,
    }
    if data.origin_ns is not None:
        provenance["time_origin_ns"] = data.origin_ns + round(start * 1e9)
    return provenance


def _report(
    source: Path,
    sha: str,
    mapping: Path,
    target: Path,
    meta: RecordingMeta,
    data: SourceData,
    made: Assembled,
) -> ImportReport:
    table = made.table
    return ImportReport(
        source=str(source),
        source_format=data.format,  # type: ignore[arg-type]
        source_sha256=sha,
        mapping=str(mapping),
        recording=str(target),
        recording_id=meta.recording_id,
        robot=meta.robot,
        split=meta.split,
        sample_rate=meta.sample_rate,
        rows_in=data.rows_in,
        rows_out=len(table),
        duration_in=data.duration_in,
        duration_out=float(table["time"].iloc[-1]),
        dropped_rows=data.dropped_rows,
        columns=made.columns,
        warnings=made.warnings,
    )


def _format_and_mapping(
    kind: InputKind, source: Path, mapping_path: Path, labels: LabelMode | None
) -> tuple[InputFormat, ImportMapping]:
    """The log's format and its mapping, the mapping's label mode replaced by ``labels``."""
    fmt = input_format(kind, source)
    spec = load_mapping(mapping_path, fmt.mapping_kind)
    if labels is not None:
        spec = spec.model_copy(update={"labels": spec.labels.model_copy(update={"mode": labels})})
    return fmt, spec


def _label_provenance(spec: ImportMapping, made: Assembled) -> dict[str, str]:
    """``{"labels": "fused"}`` where fused labels were derived from the log's poses."""
    if spec.labels.mode == "fused" and any(c.kind == "derived" for c in made.columns):
        return {"labels": "fused"}
    return {}


def import_log(
    kind: InputKind,
    source: Path | str,
    mapping: Path | str,
    out_dir: Path | str,
    *,
    robot: str | None = None,
    recording_id: str | None = None,
    split: Split | None = None,
    force: bool = False,
    table_format: Literal["parquet", "csv"] = "parquet",
    labels: LabelMode | None = None,
) -> ImportResult:
    """Import one log as a canonical recording in ``out_dir``.

    Parameters
    ----------
    kind
        A key of :data:`FORMATS`: ``"csv"``, ``"parquet"``, ``"rosbag"`` (ROS 1 ``.bag`` file,
        ROS 2 bag folder or bare ``.mcap`` file) or ``"mcap"``.
    source
        The log.
    mapping
        The mapping TOML file.
    out_dir
        Where the recording goes; a data-folder robot's folder when it holds ``robot.toml``
        (its name is then the robot's, and fin count and sample rate are checked against it).
    robot
        Robot name for the sidecar (default: ``robot.toml``'s, the mapping's, or the folder's
        name); an installed robot plugin's name checks the mapping against its descriptor.
    recording_id
        Default: the log's file name without suffix.
    split
        Split hint (default: the mapping's).
    force
        Replace an existing recording, sidecar and report.
    table_format
        Format of the recording table.
    labels
        How labels are derived from the poses when the mapping maps none: ``poses`` or
        ``fused`` (default: the mapping's ``[labels] mode``, else ``poses``); fused labels are
        noted in the sidecar's provenance (``labels``).

    Raises
    ------
    MappingError, SourceError
        A bad mapping, an unknown format, or a log that cannot become a recording; every
        problem listed.
    PluginError
        The robot names an installed plugin that fails to load.
    FileExistsError
        The recording, sidecar or report exists and ``force`` is false.
    """
    source, mapping_path, out_dir = Path(source), Path(mapping), Path(out_dir)
    fmt, spec = _format_and_mapping(kind, source, mapping_path, labels)
    name, descriptor, where = _robot(robot, spec, out_dir, str(mapping_path))
    if descriptor is not None:
        _check_descriptor(spec, fmt.mapping_kind, descriptor, where, str(mapping_path))
    rid, target, report_file = _target(source, recording_id, out_dir, table_format, force)

    data = fmt.read(source, spec)
    made = assemble(data, spec, _acceleration(spec, fmt.mapping_kind), descriptor)
    split = split or spec.split
    if split is None:
        made.warnings.append("no split hint: pass --split train|val|test (dadyn run needs one)")
    sha = sha256_of(source)
    provenance = _provenance(kind, source, sha, mapping_path, data, made.start)
    provenance |= _label_provenance(spec, made)
    meta = RecordingMeta(
        robot=name,
        recording_id=rid,
        sample_rate=spec.sample_rate,
        split=split,
        provenance=provenance,
    )
    recording = Recording(meta=meta, table=made.table)
    write_recording(recording, target, force=force)
    report = _report(source, sha, mapping_path, target, meta, data, made)
    atomic_write_text(report_file, report.model_dump_json(indent=2) + "\n", force=force)
    return ImportResult(recording, target, report, report_file)
