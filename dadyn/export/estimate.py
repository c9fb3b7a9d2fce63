"""A whole log through an export: read it, check it fits, estimate, score, dead-reckon.

A log is a canonical recording (table + sidecar) or, with a mapping, anything ``dadyn import``
reads (CSV, Parquet, ROS bag, MCAP), converted by the importer pipeline first.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from dadyn.atomic import atomic_path, atomic_write_bytes
from dadyn.data.io import read_recording, sidecar_path
from dadyn.data.recording import Recording, RecordingMeta
from dadyn.data.schema import LABEL_COLUMNS
from dadyn.evaluate import component_metrics
from dadyn.export.checks import check_recording, warn_repairs
from dadyn.export.dead_reckoning import Track, dead_reckon, has_poses
from dadyn.export.errors import InputMismatchError
from dadyn.export.estimator import Estimator
from dadyn.export.metadata import ExportMeta

RATE_TOLERANCE = 0.01
"""Relative difference between a log's and the model's sample rates still accepted."""


@dataclass(frozen=True)
class Log:
    """A log as canonical samples, with its sample rate (sidecar's, checked against time)."""

    table: pd.DataFrame
    sample_rate: float
    source: str
    meta: RecordingMeta | None = None
    """The sidecar (or the importer's metadata): what :func:`estimate_log` validates."""
    sidecar: str | None = None


def _kind(path: Path) -> str:
    if path.suffix == ".csv":
        return "csv"
    if path.suffix == ".parquet":
        return "parquet"
    return "rosbag"


def read_log(path: Path | str, mapping: Path | str | None = None) -> Log:
    """The canonical samples of ``path``: read as a recording, or imported with ``mapping``
    (format from the suffix: ``.csv``, ``.parquet``, else a ROS 1/2 bag or MCAP file)."""
    path = Path(path)
    if mapping is None:
        rec = read_recording(path)
        sidecar = str(sidecar_path(path))
        return Log(rec.table, rec.meta.sample_rate, str(path), rec.meta, sidecar)
    from dadyn.importers.pipeline import import_log

    with tempfile.TemporaryDirectory(prefix="dadyn-estimate-") as tmp:
        done = import_log(_kind(path), path, mapping, Path(tmp), split="test")
        rec = done.recording
        return Log(rec.table, rec.meta.sample_rate, str(path), rec.meta)


def check_log(log: Log, est: Estimator) -> None:
    """Refuse a log shorter than the model's window, that lacks a column the model reads or
    runs at another sample rate.

    Raises
    ------
    InputMismatchError
        Naming the missing columns and both rates.
    """
    problems = []
    if len(log.table) < est.window_length:
        problems.append(
            f"has {len(log.table)} samples, fewer than the model's window of "
            f"{est.window_length} samples ({est.window_length / est.sample_rate:g} s); give a "
            "longer log"
        )
    missing = [c for c in est.columns if c not in log.table.columns]
    if missing:
        problems.append(f"lacks column(s) {', '.join(missing)} that the model reads")
    steps = np.diff(log.table["time"].to_numpy(float))
    measured = 1.0 / float(np.median(steps)) if len(steps) else log.sample_rate
    want = est.sample_rate
    for name, rate in (("its sidecar gives", log.sample_rate), ("its time stamps give", measured)):
        if abs(rate - want) > RATE_TOLERANCE * want:
            problems.append(
                f"{name} a sample rate of {rate:g} Hz, the model expects {want:g} Hz "
                "(resample it, e.g. with dadyn import and sample_rate in the mapping)"
            )
    if problems:
        raise InputMismatchError(f"{log.source}: " + "; ".join(problems))


def run_window_ends(n: int, meta: ExportMeta) -> np.ndarray:
    """The last sample of each window the run cuts from an ``n``-sample recording: windows of
    ``window_length`` starting every ``window_stride`` samples from the first, while the window
    and the next one (``window_horizon`` later) both end inside the recording, as
    :func:`dadyn.data.windows.make_window_set` cuts them. A window's label is its last
    sample's."""
    last_start = n - meta.window_length - meta.window_horizon
    if last_start < 0:
        return np.zeros(0, dtype=np.int64)
    return np.arange(0, last_start + 1, meta.window_stride) + meta.window_length - 1


@dataclass(frozen=True)
class Estimate:
    """Per-sample estimates of a log, and what the log allowed to score them by."""

    time: np.ndarray
    velocity: np.ndarray
    """(N, 3), NaN where no estimate (warm-up, gaps)."""
    metrics: dict[str, float] | None
    """Errors over every sample with a label and an estimate."""
    track: Track | None
    window_metrics: dict[str, float] | None = None
    """Errors at the run's windows (:func:`run_window_ends`) with a label and an estimate: what
    the run reports for the recording."""
    window_ends: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    """The last sample of each window ``window_metrics`` scores."""
    labelled_windows: int = 0
    """The run's windows with a label, estimated or not."""

    def table(self) -> pd.DataFrame:
        """``time, vx, vy, wz`` at the samples with an estimate."""
        ok = np.isfinite(self.velocity).all(axis=1)
        out = pd.DataFrame(self.velocity[ok].astype(np.float64), columns=list(LABEL_COLUMNS))
        out.insert(0, "time", self.time[ok])
        return out


def _scored(truth: np.ndarray, velocity: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The ``rows`` with every label component and an estimate."""
    ok = np.isfinite(truth[rows]).all(axis=1) & np.isfinite(velocity[rows]).all(axis=1)
    return rows[ok]


def _metrics(truth: np.ndarray, velocity: np.ndarray, rows: np.ndarray) -> dict[str, float] | None:
    if not len(rows):
        return None
    return component_metrics(truth[rows], velocity[rows].astype(np.float64))


def estimate_log(est: Estimator, log: Log, *, robot: str | None = None) -> Estimate:
    """Check ``log`` against the model, estimate every sample, score against its labels (at
    every sample, and at the run's windows) and dead-reckon against its poses when it has
    them.

    A log with metadata then gets ``recordings validate``'s checks against the model's robot,
    or ``robot`` (the one that recorded it; :func:`dadyn.export.checks.check_recording`)."""
    check_log(log, est)
    if log.meta is not None:
        recording = Recording(log.meta, log.table)
        check_recording(recording, est.meta, source=log.source, sidecar=log.sidecar, robot=robot)
    table = log.table
    samples = table[est.columns].to_numpy(np.float64)
    velocity = est.estimate(samples)
    warn_repairs(samples, velocity, est.window_length, est.max_gap, log.source)
    track = dead_reckon(table, velocity) if has_poses(table) else None
    time = table["time"].to_numpy(float)
    if not all(c in table.columns for c in LABEL_COLUMNS):
        return Estimate(time, velocity, None, track)
    truth = table[list(LABEL_COLUMNS)].to_numpy(float)
    every = _scored(truth, velocity, np.arange(len(table)))
    ends = run_window_ends(len(table), est.meta)
    labelled = ends[np.isfinite(truth[ends]).all(axis=1)]
    windows = _scored(truth, velocity, labelled)
    return Estimate(
        time,
        velocity,
        _metrics(truth, velocity, every),
        track,
        window_metrics=_metrics(truth, velocity, windows),
        window_ends=windows,
        labelled_windows=len(labelled),
    )


def write_estimate(result: Estimate, out: Path | str, *, force: bool = False) -> Path:
    """Write ``time, vx, vy, wz`` as CSV or Parquet (by the suffix of ``out``), atomically."""
    out = Path(out)
    if out.suffix not in (".csv", ".parquet"):
        raise InputMismatchError(f"{out}: the output must end in .csv or .parquet")
    with atomic_path(out, force=force) as tmp:
        if out.suffix == ".csv":
            result.table().to_csv(tmp, index=False)
        else:
            result.table().to_parquet(tmp, index=False)
    return out


def plot_track(track: Track, out: Path | str, *, title: str, force: bool = False) -> Path:
    """The dead-reckoned track against the camera's, as a PNG (the run report's figure,
    :func:`dadyn.report.plots.plot_trajectories`, with one track)."""
    from dadyn.report.plots import figure_bytes, plot_trajectories

    fig = plot_trajectories(
        track.camera,
        {"estimate": track},
        title=f"{title}, {track.distance:.1f} m travelled",
        colors={"estimate": "tab:blue"},
    )
    return atomic_write_bytes(Path(out), figure_bytes(fig, "png"), force=force)
