"""Importers: a lab's CSV, Parquet, ROS bag or MCAP logs → canonical recordings.

A TOML mapping (:mod:`~dadyn.importers.mapping`) names the source of each canonical column and
its unit; the pipeline (:mod:`~dadyn.importers.pipeline`) checks the data, resamples it onto one
fixed-rate grid (:mod:`~dadyn.importers.resample`), derives labels from poses where none are
mapped, and writes the recording, its sidecar and an import report
(:mod:`~dadyn.importers.report`) that counts every sample dropped or filled.
"""

from dadyn.importers.errors import ImporterError, Issue, MappingError, SourceError
from dadyn.importers.mapping import ImportMapping, load_mapping
from dadyn.importers.pipeline import FORMATS, ImportResult, InputFormat, InputKind, import_log
from dadyn.importers.report import ColumnReport, ImportReport, report_path

__all__ = [
    "FORMATS",
    "ColumnReport",
    "ImportMapping",
    "ImportReport",
    "ImportResult",
    "ImporterError",
    "InputFormat",
    "InputKind",
    "Issue",
    "MappingError",
    "SourceError",
    "import_log",
    "load_mapping",
    "report_path",
]
