"""Importers: a lab's CSV, Parquet, ROS bag or MCAP logs → canonical recordings.

A TOML mapping (:mod:`~dadyn.importers.mapping`) names the source of each canonical column and
its unit; an input format (:mod:`~dadyn.importers.format`, the ``dadyn.formats`` plugin group)
reads the log into signals; the assembly (:mod:`~dadyn.importers.assembly`) checks them
(:mod:`~dadyn.importers.signal_checks`), resamples them onto one fixed-rate grid
(:mod:`~dadyn.importers.on_grid`, :mod:`~dadyn.importers.resample`) and derives labels from
poses where none are mapped (:mod:`~dadyn.importers.labels`); :func:`import_log`
(:mod:`~dadyn.importers.pipeline`) writes the recording, its sidecar and an import report
(:mod:`~dadyn.importers.report`) that counts every sample dropped or filled.

The names below are imported on first use, so that importing one submodule (e.g.
``dadyn.importers.format``, which the command line reads) does not pull in numpy or pandas.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dadyn.lazy import lazy_exports

if TYPE_CHECKING:
    from dadyn.importers.errors import ImporterError, Issue, MappingError, SourceError
    from dadyn.importers.format import InputFormat
    from dadyn.importers.mapping import ImportMapping, load_mapping
    from dadyn.importers.pipeline import ImportResult, InputKind, import_log, input_format
    from dadyn.importers.report import ColumnReport, ImportReport, report_path

_EXPORTS: dict[str, str] = {
    "ImporterError": "dadyn.importers.errors",
    "Issue": "dadyn.importers.errors",
    "MappingError": "dadyn.importers.errors",
    "SourceError": "dadyn.importers.errors",
    "InputFormat": "dadyn.importers.format",
    "ImportMapping": "dadyn.importers.mapping",
    "load_mapping": "dadyn.importers.mapping",
    "ImportResult": "dadyn.importers.pipeline",
    "InputKind": "dadyn.importers.pipeline",
    "import_log": "dadyn.importers.pipeline",
    "input_format": "dadyn.importers.pipeline",
    "ColumnReport": "dadyn.importers.report",
    "ImportReport": "dadyn.importers.report",
    "report_path": "dadyn.importers.report",
}

__all__ = [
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
    "input_format",
    "load_mapping",
    "report_path",
]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
