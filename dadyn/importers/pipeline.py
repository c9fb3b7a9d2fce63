"""The import itself: a log, its format and mapping → a canonical recording in a folder.

:func:`import_log` finds the format in the ``formats`` registry (:mod:`dadyn.importers.format`),
reads the log with the mapping, checks it against the robot it is for, assembles the canonical
table (:func:`~dadyn.importers.assembly.assemble`) and writes the recording (atomic, no
overwrite without ``force``), its sidecar (provenance: the source file and its SHA-256, the
mapping and its SHA-256) and the import report ``<recording>.import.json``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from dadyn.atomic import atomic_write_text, exists_error
from dadyn.data.io import sidecar_path, write_recording
from dadyn.data.label_mode import LabelMode
from dadyn.data.recording import Recording, RecordingMeta, Split
from dadyn.data.schema import count_fins
from dadyn.folder_robot import ROBOT_FILE, folder_robot, resolve_robot
from dadyn.importers.assembly import Assembled, assemble
from dadyn.importers.errors import Issue, MappingError, SourceError
from dadyn.importers.format import InputFormat
from dadyn.importers.mapping import AccelerationSpec, ImportMapping, SourceKind, load_mapping
from dadyn.importers.report import ImportReport, report_path
from dadyn.importers.signals import SourceData, sha256_of
from dadyn.names import name_issue

if TYPE_CHECKING:
    from dadyn.robot import RobotDescriptor

__all__ = [
    "Assembled",
    "ImportResult",
    "InputFormat",
    "InputKind",
    "acceleration_spec",
    "assemble",
    "import_log",
    "input_format",
    "read_source",
]

InputKind = str
"""An input format's name: an installed ``formats`` plugin (``dadyn plugins list formats``)."""


@dataclass(frozen=True)
class ImportResult:
    """What :func:`import_log` wrote."""

    recording: Recording
    path: Path
    report: ImportReport
    report_path: Path


def input_format(kind: InputKind, source: Path | str) -> InputFormat:
    """The installed input format named ``kind``, built with its default config.

    Raises
    ------
    SourceError
        No such format; the message lists the installed ones.
    PluginError
        The format's plugin fails to load or breaks the contract.
    """
    from dadyn.registry import registry

    formats = registry("formats")
    if kind not in formats.names():
        known = ", ".join(formats.names())
        raise SourceError(
            Issue(str(source), None, f"unknown input format {kind!r}; the known ones: {known}")
        )
    fmt: InputFormat = formats.create(kind)
    return fmt


def read_source(kind: InputKind, path: Path, mapping: ImportMapping) -> SourceData:
    """Read ``path`` as the installed format ``kind`` into signals."""
    return input_format(kind, path).read(path, mapping)


def acceleration_spec(mapping: ImportMapping, kind: SourceKind) -> AccelerationSpec:
    """What the accelerations hold: a bag's IMU topic says (body frame, gravity as declared),
    a table's ``[acceleration]`` does."""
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
    where = "--recording-id" if recording_id else "recording id (from the file name)"
    issue = name_issue("recording id", rid, str(source), where)
    if issue is not None:
        raise SourceError(issue)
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
        source_format=data.format,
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
        An installed format (:func:`input_format`): ``"csv"``, ``"parquet"``, ``"rosbag"``
        (a ROS 1 or 2 bag, or a bare ``.mcap`` file), ``"mcap"``, or a plugin's.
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
        The robot names an installed plugin that fails to load, or the format's plugin does.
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
    made = assemble(data, spec, acceleration_spec(spec, fmt.mapping_kind), descriptor)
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
