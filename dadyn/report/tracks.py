"""Dead reckoning of a saved run's test recordings: each row's predictions and the IMU heading
integrated into a planar track, against the camera's.

The run predicts at its window ends only (one sample in ``window.stride``, and only windows
with a label); each prediction is held until the next, the rule ``dadyn estimate`` applies to
samples without an estimate (:func:`dadyn.export.dead_reckoning.on_samples`,
:func:`~dadyn.export.dead_reckoning.dead_reckon`). Where the recording holds the simulator's
true velocity, it is integrated the same way, at the same samples, as a reference: what the
integration and the heading alone leave.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from dadyn.data.schema import TRUTH_COLUMNS
from dadyn.errors import DadynError
from dadyn.export.dead_reckoning import Track, dead_reckon, has_poses, on_samples
from dadyn.report.saved import SavedRun

TRUE_VELOCITY = "true velocity (simulator)"
"""The reference track's name: the simulator's velocity at the rows' samples."""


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
    """

    recording: str
    camera: np.ndarray
    tracks: dict[str, Track]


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


def _track(table: pd.DataFrame, at: np.ndarray, velocity: np.ndarray) -> Track | None:
    """``velocity`` at the time stamps ``at`` dead-reckoned over ``table``; None where it
    cannot start (no sample with an estimate and a pose) or ``at`` is not the table's."""
    try:
        return dead_reckon(table, on_samples(table["time"].to_numpy(float), at, velocity))
    except ValueError:
        return None


def recording_tracks(run: SavedRun, recording: str) -> RecordingTracks | None:
    """The tracks of ``recording``; None without poses, or without the predictions' time
    stamps to place them at."""
    table = run.tracks.get(recording)
    at = run.time(recording)
    if table is None or at is None or not has_poses(table):
        return None
    time = table["time"].to_numpy(float)
    out: dict[str, Track] = {}
    for model, recs in run.predictions.items():
        if recording in recs and (track := _track(table, at, recs[recording])) is not None:
            out[model] = track
    if all(c in table.columns for c in TRUTH_COLUMNS):
        idx = np.searchsorted(time, at).clip(0, len(time) - 1)
        truth = table[list(TRUTH_COLUMNS)].to_numpy(float)[idx]
        if (track := _track(table, at, truth)) is not None:
            out[TRUE_VELOCITY] = track
    camera = table[["pose_x", "pose_y"]].to_numpy(float)
    return RecordingTracks(recording, camera, out) if out else None


def run_tracks(run: SavedRun) -> list[RecordingTracks]:
    """Every test recording's tracks that ``run`` can draw, in the order of its recordings."""
    found = (recording_tracks(run, rid) for rid in run.recordings)
    return [t for t in found if t is not None]
