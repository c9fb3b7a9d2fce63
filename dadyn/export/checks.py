"""The checks of ``dadyn recordings validate``, run on what an export is given to estimate.

A log (``dadyn estimate``) or a table (``Estimator.estimate(table)``) gets the format,
sidecar and physical range checks of :func:`dadyn.data.validate.validate_recording`, against
the descriptor of the robot the model was exported for, so that a 1e300 spike or labels in
cm/s are refused (or warned about, with counts) exactly as ``validate`` would, instead of
quietly dropping estimates or printing a meaningless RMSE. A log whose sidecar names another
robot is refused unless the caller says which robot recorded it (``--robot``).
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import numpy as np

from dadyn.data.ranges import RangeWarning
from dadyn.data.recording import Recording, RecordingMeta
from dadyn.data.validate import RecordingError, validate_recording
from dadyn.errors import Issue
from dadyn.export.errors import InputMismatchError

if TYPE_CHECKING:
    import pandas as pd

    from dadyn.export.metadata import ExportMeta
    from dadyn.robot import RobotDescriptor

__all__ = [
    "GapWarning",
    "OtherRobotWarning",
    "check_recording",
    "check_table",
    "robot_descriptor",
    "warn_repairs",
]


class OtherRobotWarning(UserWarning):
    """A log of another robot than the model's, estimated because ``--robot`` says so."""


class GapWarning(UserWarning):
    """Samples with a missing value that the estimator held over, or that got no estimate."""


def robot_descriptor(name: str) -> RobotDescriptor | None:
    """The descriptor of the installed robot (plugin or folder) ``name``, or ``None`` (with a
    :class:`~dadyn.data.ranges.RangeWarning`) when none is installed."""
    from dadyn.folder_robot import resolve_robot
    from dadyn.registry import PluginError

    try:
        return resolve_robot(name).descriptor()
    except PluginError:
        warnings.warn(
            f"robot {name!r} is not installed; the log's ranges are checked without its "
            "descriptor (fin count, sizes and sample rate unchecked)",
            RangeWarning,
            stacklevel=3,
        )
        return None


def _log_robot(meta: ExportMeta, named: str, sidecar: str, robot: str | None) -> str:
    """The robot to check a log against: ``robot`` when given, else the model's, refusing a
    sidecar that names another."""
    if robot is not None:
        if robot != meta.robot:
            warnings.warn(
                f"{sidecar}: a {robot!r} log through a model exported for {meta.robot!r}, "
                "as --robot says; its estimates are a transfer, not the model's own robot",
                OtherRobotWarning,
                stacklevel=3,
            )
        return robot
    if named != meta.robot:
        raise InputMismatchError(
            Issue(
                sidecar,
                None,
                f"field 'robot' is {named!r}, but the model reads {meta.robot!r} samples; "
                f"estimate a {meta.robot!r} log, or pass --robot {named} to run this one "
                "through the model anyway",
            )
        )
    return meta.robot


def check_recording(
    recording: Recording,
    meta: ExportMeta,
    *,
    source: str,
    sidecar: str | None = None,
    robot: str | None = None,
) -> None:
    """Run ``recordings validate``'s checks on ``recording`` before the model ``meta`` reads it.

    Parameters
    ----------
    recording
        The log, as a recording (table and sidecar).
    meta
        The export's metadata: the model's robot.
    source, sidecar
        Where the table and its sidecar come from, for messages.
    robot
        The robot that recorded the log, when it is not the model's (``--robot``).

    Raises
    ------
    InputMismatchError
        The sidecar names another robot than the model's and ``robot`` is not given.
    RecordingError
        Every problem ``recordings validate`` reports, one a line. Its warnings are issued
        as :class:`~dadyn.data.ranges.RangeWarning` (with the rows and counts).
    """
    meta_source = sidecar or source
    name = _log_robot(meta, recording.meta.robot, meta_source, robot)
    descriptor = robot_descriptor(name)
    found: list[Issue] = []
    problems = validate_recording(
        recording, source=source, descriptor=descriptor, sidecar=meta_source, warnings=found
    )
    if problems:
        raise RecordingError(problems)
    for issue in found:
        warnings.warn(str(issue), RangeWarning, stacklevel=3)


def check_table(
    table: pd.DataFrame, meta: ExportMeta, *, source: str = "table", robot: str | None = None
) -> None:
    """:func:`check_recording` for a bare canonical table, at the model's sample rate, read as
    the model's robot's (or ``robot``'s) recording."""
    missing = [c for c in meta.input_columns if c not in table.columns]
    if missing:
        raise InputMismatchError(
            f"{source}: lacks column(s) {', '.join(missing)} that the model reads"
        )
    rec_meta = RecordingMeta(
        robot=robot or meta.robot, recording_id="table", sample_rate=meta.sample_rate
    )
    check_recording(Recording(rec_meta, table), meta, source=source, robot=robot)


def warn_repairs(
    samples: np.ndarray, velocity: np.ndarray, window: int, max_gap: int, source: str
) -> None:
    """Say, with counts, what the NaN-gap rule (:mod:`dadyn.export.gaps`) did to a log:
    samples with a missing or non-finite value (held for up to ``max_gap`` samples) and
    samples past the first window that got no estimate."""
    missing = int((~np.isfinite(samples)).any(axis=1).sum())
    lost = int((~np.isfinite(velocity[window - 1 :])).any(axis=1).sum())
    if missing or lost:
        warnings.warn(
            f"{source}: {missing} of {len(samples)} samples have a missing or non-finite "
            f"value (each held for up to {max_gap} samples); {lost} samples after the first "
            f"window got no estimate",
            GapWarning,
            stacklevel=3,
        )
