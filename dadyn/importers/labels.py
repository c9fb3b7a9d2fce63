"""The recording's labels: kept where the mapping maps them, else derived from the poses.

Labels come from the camera poses alone (``[labels] mode = poses``) or fused with the IMU
(``fused``, :func:`dadyn.data.fused_labels.labels_from_table`); the accelerations then enter
in the canonical heading frame (:func:`heading_frame`), as they do in the recording.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from dadyn.data.fused_labels import FUSED_INPUTS, labels_from_table
from dadyn.data.schema import LABEL_COLUMNS, POSE_COLUMNS
from dadyn.importers.errors import Issue
from dadyn.importers.mapping import AccelerationSpec, ImportMapping, LabelSpec
from dadyn.importers.on_grid import Column
from dadyn.importers.resample import Counts
from dadyn.importers.signals import Signal, SourceData

__all__ = ["derive_labels", "heading_frame"]


def heading_frame(table: dict[str, np.ndarray], accel: AccelerationSpec) -> None:
    """Turn ``table``'s accelerations into the canonical heading frame, gravity removed, in
    place: rotated by roll and pitch when the mapping declares them body-frame."""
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
    columns: dict[str, Column], time: np.ndarray, fused: bool, accel: AccelerationSpec
) -> pd.DataFrame:
    """What :func:`~dadyn.data.fused_labels.labels_from_table` reads: time, poses and, for
    fused labels, the IMU columns with the accelerations in the canonical heading frame."""
    table = {"time": time, **{c: columns[c].values for c in POSE_COLUMNS}}
    if fused:
        imu = {c: columns[c].values for c in ("roll", "pitch", "acc_x", "acc_y", "acc_z")}
        heading_frame(imu, accel)
        table |= {c: imu[c] if c in imu else columns[c].values for c in FUSED_INPUTS}
    return pd.DataFrame(table)


def _mapped_labels(
    mapped: list[Signal],
    columns: dict[str, Column],
    spec: LabelSpec,
    source: str,
    errors: list[Issue],
    warnings: list[str],
) -> bool:
    """True when the labels are settled without the poses (mapped ones kept, or none to be
    had: an error or warning appended); False when they are to be derived from the poses."""
    have_poses = all(c in columns for c in POSE_COLUMNS)
    where = ", ".join(s.place.what for s in mapped)
    if mapped and not any(np.isfinite(s.values).any() for s in mapped):
        if have_poses and spec.from_poses:
            warnings.append(f"{where}: the labels are all NaN; derived from the poses instead")
            for c in LABEL_COLUMNS:
                columns.pop(c, None)
            return False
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
        return True
    if mapped:
        if spec.mode == "fused":
            warnings.append(
                f"{where}: the labels are mapped, so they are kept; [labels] mode = fused (or "
                "--labels fused) derives labels only when vx, vy and wz are not mapped"
            )
        return True
    if not (have_poses and spec.from_poses):
        message = (
            "no labels: map vx, vy and wz, or pose_x, pose_y and pose_yaw (labels are derived "
            "from poses)"
        )
        if spec.required:
            errors.append(Issue(source, None, f"{message}, or set [labels] required = false"))
        else:
            warnings.append(message)
        return True
    return False


def derive_labels(
    by_name: dict[str, Signal],
    columns: dict[str, Column],
    time: np.ndarray,
    mapping: ImportMapping,
    data: SourceData,
    accel: AccelerationSpec,
    errors: list[Issue],
    warnings: list[str],
) -> None:
    """Keep the mapped labels, or add ``vx``, ``vy`` and ``wz`` derived from the poses to
    ``columns``; what cannot be had is an error when ``[labels] required``, else a warning."""
    spec = mapping.labels
    source = str(data.path)
    mapped = [by_name[c] for c in LABEL_COLUMNS if c in by_name]
    if _mapped_labels(mapped, columns, spec, source, errors, warnings):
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
        columns[c] = Column(values, counts, None, "derived", inputs)
