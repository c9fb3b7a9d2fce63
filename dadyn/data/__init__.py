"""Canonical recordings: schema, validation, reading and writing, labels from poses (and fused
with the IMU).

The names below are imported on first use, so that importing one submodule (e.g.
``dadyn.data.recording``) does not pull in scipy or pyarrow.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dadyn.lazy import lazy_exports

if TYPE_CHECKING:
    from dadyn.data.fused_labels import fused_labels, labels_from_table
    from dadyn.data.io import read_recording, read_recording_folder, read_sidecar, write_recording
    from dadyn.data.labels import labels_from_pose_table, labels_from_poses
    from dadyn.data.recording import Recording, RecordingMeta
    from dadyn.data.schema import (
        DIAGNOSTIC_COLUMNS,
        FIN_FREQ_COLUMN,
        LABEL_COLUMNS,
        POSE_COLUMNS,
        SENSOR_COLUMNS,
        column_unit,
        count_fins,
        fin_columns,
    )
    from dadyn.data.validate import RecordingError, validate_recording, validate_table
    from dadyn.errors import Issue

_EXPORTS: dict[str, str] = {
    "fused_labels": "dadyn.data.fused_labels",
    "labels_from_table": "dadyn.data.fused_labels",
    "read_recording": "dadyn.data.io",
    "read_recording_folder": "dadyn.data.io",
    "read_sidecar": "dadyn.data.io",
    "write_recording": "dadyn.data.io",
    "labels_from_pose_table": "dadyn.data.labels",
    "labels_from_poses": "dadyn.data.labels",
    "Recording": "dadyn.data.recording",
    "RecordingMeta": "dadyn.data.recording",
    "DIAGNOSTIC_COLUMNS": "dadyn.data.schema",
    "FIN_FREQ_COLUMN": "dadyn.data.schema",
    "LABEL_COLUMNS": "dadyn.data.schema",
    "POSE_COLUMNS": "dadyn.data.schema",
    "SENSOR_COLUMNS": "dadyn.data.schema",
    "column_unit": "dadyn.data.schema",
    "count_fins": "dadyn.data.schema",
    "fin_columns": "dadyn.data.schema",
    "Issue": "dadyn.errors",
    "RecordingError": "dadyn.data.validate",
    "validate_recording": "dadyn.data.validate",
    "validate_table": "dadyn.data.validate",
}

__all__ = [
    "DIAGNOSTIC_COLUMNS",
    "FIN_FREQ_COLUMN",
    "LABEL_COLUMNS",
    "POSE_COLUMNS",
    "SENSOR_COLUMNS",
    "Issue",
    "Recording",
    "RecordingError",
    "RecordingMeta",
    "column_unit",
    "count_fins",
    "fin_columns",
    "fused_labels",
    "labels_from_pose_table",
    "labels_from_poses",
    "labels_from_table",
    "read_recording",
    "read_recording_folder",
    "read_sidecar",
    "validate_recording",
    "validate_table",
    "write_recording",
]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
