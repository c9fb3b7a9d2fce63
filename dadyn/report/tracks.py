"""Dead reckoning of a saved run's test recordings: each row's predictions and the IMU heading
integrated into a planar track, against the camera's.

The run predicts at its window ends only (one sample in ``window.stride``, and only windows
with a label); each prediction is held until the next, the rule ``dadyn estimate`` applies to
samples without an estimate (:func:`dadyn.export.dead_reckoning.on_samples`,
:func:`~dadyn.export.dead_reckoning.dead_reckon`). Where the recording holds the simulator's
true velocity, it is integrated the same way, at the same samples, as a reference: what the
integration and the heading alone leave.

Where the recording holds the filter's inputs (``gyro_z``; tracks.npz of a run written since
the fused-odometry filter), each label-free row's estimates, the true velocity and the gyro
alone also go through the filter (:func:`dadyn.export.dead_reckoning.fuse`, docs/odometry.md)
with the target robot's sensor figures (:func:`dadyn.odometry.from_descriptor`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from dadyn.data.schema import TRUTH_COLUMNS
from dadyn.errors import DadynError
from dadyn.export.dead_reckoning import FusedResult, Track, dead_reckon, fuse, has_poses, on_samples
from dadyn.odometry import OdometryConfig, OdometryInputError, from_descriptor
from dadyn.report.saved import SavedRun


class FusedTrackWarning(UserWarning):
    """A row whose estimates the filter refuses (e.g. a saved std of zero): the report goes
    on without its fused track and says why."""


TRUE_VELOCITY = "true velocity (simulator)"
"""The reference track's name: the simulator's velocity at the rows' samples."""
GYRO_ONLY = "gyro alone (no velocity)"
"""The filter's floor without any velocity update: heading from the gyro, the position held."""


@dataclass(frozen=True)
class RecordingTracks:
    """One test recording's camera track and each row's dead-reckoned track.

    Attributes
    ----------
    recording
        The recording id.
    camera
        (N, 2) camera x, y [m] over the whole recording, NaN where no pose.
    tracks
        Row → its track, in the run's row order, then :data:`TRUE_VELOCITY` where recorded.
    fused
        The label-free rows', :data:`TRUE_VELOCITY`'s and :data:`GYRO_ONLY`'s fused tracks
        (empty without the filter's inputs).
    """

    recording: str
    camera: np.ndarray
    tracks: dict[str, Track]
    fused: dict[str, FusedResult] = field(default_factory=dict)


def label_free_rows(run: SavedRun) -> list[str] | None:
    """The rows of ``run`` fitted without target labels that estimate vx and vy (what a track
    needs), in the run's order; None when the run's config or its row list cannot be read
    back."""
    from dadyn.experiment import ExperimentConfig, resolve_rows
    from dadyn.registry import PluginError

    try:
        rows = resolve_rows(ExperimentConfig.model_validate(run.config).rows)
    except (KeyError, PluginError, DadynError, ValueError):
        return None
    free = {r.name for r in rows if "target" not in r.trains_on and {"vx", "vy"} <= set(r.predicts)}
    return [m for m in run.predictions if m in free]


def odometry_config(run: SavedRun) -> OdometryConfig:
    """The filter's figures for ``run``'s target robot (its descriptor's sensors), or the
    defaults where the robot cannot be resolved again."""
    from dadyn.experiment import ExperimentConfig
    from dadyn.folder_robot import resolve_robot
    from dadyn.registry import PluginError

    try:
        target = ExperimentConfig.model_validate(run.config).target
        return from_descriptor(resolve_robot(target.name, target.params).descriptor())
    except (KeyError, PluginError, DadynError, ValueError):
        return OdometryConfig()


def _fused(
    table: pd.DataFrame,
    velocity: np.ndarray | None,
    variance: np.ndarray | None,
    config: OdometryConfig,
    log: str,
) -> FusedResult | None:
    try:
        return fuse(table, velocity, config, variance=variance, log=log)
    except OdometryInputError as err:
        warnings.warn(f"no fused track: {err}", FusedTrackWarning, stacklevel=2)
        return None


def _fused_tracks(
    table: pd.DataFrame,
    placed: dict[str, np.ndarray],
    variances: dict[str, np.ndarray],
    free: list[str] | None,
    config: OdometryConfig,
    recording: str,
) -> dict[str, FusedResult]:
    """The filter over the label-free rows (every row when unknown; with their predictive
    variance where the run saved one), the truth and the gyro alone."""
    if "gyro_z" not in table.columns:
        return {}
    names = [m for m in placed if free is None or m in free or m == TRUE_VELOCITY]
    inputs: dict[str, np.ndarray | None] = {m: placed[m] for m in names}
    inputs[GYRO_ONLY] = None
    out = {
        m: _fused(table, v, variances.get(m), config, f"{recording} ({m})")
        for m, v in inputs.items()
    }
    return {m: r for m, r in out.items() if r is not None}


def recording_tracks(
    run: SavedRun,
    recording: str,
    config: OdometryConfig | None = None,
    free: list[str] | None = None,
) -> RecordingTracks | None:
    """The tracks of ``recording``; None without poses, or without the predictions' time
    stamps to place them at. ``config``: the filter's (:func:`odometry_config`); ``free``:
    the rows to fuse (:func:`label_free_rows`)."""
    table = run.tracks.get(recording)
    at = run.time(recording)
    if table is None or at is None or not has_poses(table):
        return None
    time = table["time"].to_numpy(float)
    placed: dict[str, np.ndarray] = {}
    for model, recs in run.predictions.items():
        if recording in recs:
            placed[model] = _placed(time, at, recs[recording])
    if all(c in table.columns for c in TRUTH_COLUMNS):
        idx = np.searchsorted(time, at).clip(0, len(time) - 1)
        placed[TRUE_VELOCITY] = _placed(time, at, table[list(TRUTH_COLUMNS)].to_numpy(float)[idx])
    out: dict[str, Track] = {}
    for model, velocity in placed.items():
        if np.isfinite(velocity).any() and (track := _integrated(table, velocity)) is not None:
            out[model] = track
    variances = {
        m: _placed(time, at, recs[recording][:, :2] ** 2)
        for m, recs in run.stds.items()
        if m in out and recording in recs
    }
    fused = _fused_tracks(
        table, {m: placed[m] for m in out}, variances, free, config or OdometryConfig(), recording
    )
    camera = table[["pose_x", "pose_y"]].to_numpy(float)
    return RecordingTracks(recording, camera, out, fused) if out else None


def _placed(time: np.ndarray, at: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """``velocity`` at ``at`` on ``time``'s samples; all NaN when ``at`` is not the table's."""
    try:
        return on_samples(time, at, velocity)
    except ValueError:
        return np.full((len(time), velocity.shape[1]), np.nan)


def _integrated(table: pd.DataFrame, velocity: np.ndarray) -> Track | None:
    try:
        return dead_reckon(table, velocity)
    except ValueError:
        return None


def run_tracks(run: SavedRun) -> list[RecordingTracks]:
    """Every test recording's tracks that ``run`` can draw, in the order of its recordings."""
    config = odometry_config(run)
    free = label_free_rows(run)
    found = (recording_tracks(run, rid, config, free) for rid in run.recordings)
    return [t for t in found if t is not None]
