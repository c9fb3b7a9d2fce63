"""Reading and writing canonical recordings: a CSV or Parquet table plus its JSON sidecar.

A recording ``<dir>/<stem>.csv`` (or ``.parquet``) has its metadata in ``<dir>/<stem>.json``
(:class:`~dadyn.data.recording.RecordingMeta`). Writes are atomic and refuse to overwrite
without ``force``; reads wrap every failure in a :class:`~dadyn.data.validate.RecordingError`
naming the file.
"""

from __future__ import annotations

import csv
import json
from collections import defaultdict
from pathlib import Path
from typing import TYPE_CHECKING
from warnings import warn

import pandas as pd
import pyarrow as pa
from pydantic import ValidationError

from dadyn.atomic import atomic_path, exists_error, file_problem
from dadyn.data.ranges import RangeWarning
from dadyn.data.recording import Recording, RecordingMeta
from dadyn.data.validate import RecordingError, validate_recording
from dadyn.errors import Issue, validation_issues

if TYPE_CHECKING:
    from dadyn.robot import RobotDescriptor

__all__ = [
    "TABLE_SUFFIXES",
    "lines_text",
    "ragged_csv_lines",
    "read_recording",
    "read_recording_folder",
    "read_sidecar",
    "sidecar_path",
    "write_recording",
]

TABLE_SUFFIXES: tuple[str, ...] = (".csv", ".parquet")
_READ_ERRORS = (OSError, ValueError, pa.ArrowException)
_EXACT_CSV: dict[str, str] = (
    {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
)
"""``read_csv`` options that parse every float64 exactly (pandas 3 does by default)."""
_SHOWN_LINES = 5


def sidecar_path(path: Path | str) -> Path:
    """The sidecar ``<stem>.json`` beside a recording table."""
    return Path(path).with_suffix(".json")


def _table_format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in TABLE_SUFFIXES:
        raise RecordingError(
            Issue(
                str(path),
                None,
                f"unsupported table format {path.suffix!r} (expected .csv or .parquet)",
            )
        )
    return suffix[1:]


def _describe(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    first = text[0] if text else ""
    return f"{type(exc).__name__}: {first}" if first else type(exc).__name__


def _json_kind(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    return "an array"


class _RepeatedKey(ValueError):
    """A JSON object that gives one key twice (``json`` would keep the last silently)."""

    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _unique_keys(pairs: list[tuple[str, object]]) -> dict[str, object]:
    """``json.loads``'s ``object_pairs_hook`` that refuses a key given twice."""
    seen: set[str] = set()
    for key, _ in pairs:
        if key in seen:
            raise _RepeatedKey(key)
        seen.add(key)
    return dict(pairs)


def read_sidecar(path: Path | str) -> RecordingMeta:
    """Read and validate a sidecar JSON file.

    Raises
    ------
    RecordingError
        The file is missing, not JSON, gives a key twice, or is not a valid
        :class:`RecordingMeta`; one problem per
        invalid field, e.g. ``"runs/a.json: field 'sample_rate': Input should be greater than
        0 (got -1)"``.
    """
    path = Path(path)
    source = str(path)
    problem = file_problem(path, "sidecar")
    if problem == "file not found":
        problem = "sidecar is missing (every table needs <stem>.json)"
    if problem is not None:
        raise RecordingError(Issue(source, None, problem))
    try:
        data = json.loads(path.read_text(encoding="utf-8"), object_pairs_hook=_unique_keys)
    except _RepeatedKey as exc:
        raise RecordingError(
            Issue(source, f"field {exc.key!r}", "appears twice; give each field once")
        ) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RecordingError(
            Issue(source, None, f"cannot read the sidecar: {_describe(exc)}")
        ) from exc
    if not isinstance(data, dict):
        raise RecordingError(
            Issue(source, None, f"sidecar must be a JSON object, got {_json_kind(data)}")
        )
    try:
        return RecordingMeta.model_validate(data)
    except ValidationError as exc:
        issues = validation_issues(exc, source)
        raise RecordingError(
            [Issue(source, f"field {i.where!r}", i.message) for i in issues]
        ) from exc


def lines_text(lines: list[int]) -> str:
    """``line 7``, ``lines 7, 9`` or ``lines 7, 9, 11, 12, 13 and 4 more``."""
    if len(lines) == 1:
        return f"line {lines[0]}"
    more = len(lines) - _SHOWN_LINES
    return f"lines {', '.join(map(str, lines[:_SHOWN_LINES]))}" + (
        f" and {more} more" if more > 0 else ""
    )


def ragged_csv_lines(path: Path, n_fields: int) -> tuple[list[tuple[int, int]], list[int]]:
    """(line, fields) of the CSV lines with fewer fields than ``n_fields`` (the header's), and
    the lines with more; blank lines aside. Lines are the file's, the header being line 1."""
    short: list[tuple[int, int]] = []
    long: list[int] = []
    with path.open(newline="", encoding="utf-8", errors="replace") as handle:
        reader = csv.reader(handle)
        next(reader, None)
        for row in reader:
            if row and len(row) < n_fields:
                short.append((reader.line_num, len(row)))
            elif len(row) > n_fields:
                long.append(reader.line_num)
    return short, long


def _csv_header(path: Path) -> list[str]:
    """The header's fields as written (pandas renames repeated and empty ones)."""
    with path.open(newline="", encoding="utf-8-sig") as handle:
        return next(csv.reader(handle), [])


def _csv_shape(path: Path, table: pd.DataFrame) -> pd.DataFrame:
    """Refuse CSV lines with more or fewer fields than the header, which ``read_csv`` would
    shift into other columns or fill with NaN; name the columns as the header does."""
    source = str(path)
    header = _csv_header(path)
    short, long = ragged_csv_lines(path, len(header))
    issues = []
    if long:
        issues.append(
            Issue(
                source,
                lines_text(long),
                f"more fields than the header's {len(header)}: a separator too many (a trailing "
                "comma?) or a column without a name; the values after it would be shifted",
            )
        )
    if short:
        fields = ", ".join(str(n) for _, n in short[:_SHOWN_LINES])
        issues.append(
            Issue(
                source,
                lines_text([line for line, _ in short]),
                f"fewer fields than the header's {len(header)} ({fields}): the line is cut short "
                "(a truncated file?); its missing values cannot be told from NaN",
            )
        )
    if issues:
        raise RecordingError(issues)
    if len(header) == table.shape[1]:
        table.columns = header
    return table


def _index_as_columns(table: pd.DataFrame) -> pd.DataFrame:
    """A Parquet table with a fresh ``RangeIndex``: an unnamed range index (pandas' default,
    also after slicing) is dropped; any other index the file stores becomes its first
    column(s), so that it is validated (an unknown ``frame`` column) rather than hidden."""
    index = table.index
    if isinstance(index, pd.RangeIndex) and index.name is None:
        return table if index.start == 0 and index.step == 1 else table.reset_index(drop=True)
    return table.reset_index()


def _read_table(path: Path) -> pd.DataFrame:
    kind = _table_format(path)
    if (problem := file_problem(path, "recording's table")) is not None:
        raise RecordingError(Issue(str(path), None, problem))
    try:
        if kind == "parquet":
            return _index_as_columns(pd.read_parquet(path, engine="pyarrow"))
        table = pd.read_csv(path, **_EXACT_CSV)
    except _READ_ERRORS as exc:
        raise RecordingError(
            Issue(str(path), None, f"cannot read the {kind} table: {_describe(exc)}")
        ) from exc
    return _csv_shape(path, table)


def read_recording(
    path: Path | str,
    *,
    descriptor: RobotDescriptor | None = None,
    validate: bool = True,
    warnings: list[Issue] | None = None,
    robot_source: str | None = None,
) -> Recording:
    """Read a recording table and its sidecar.

    Parameters
    ----------
    path
        The ``.csv`` or ``.parquet`` table; its sidecar is ``<stem>.json`` beside it.
    descriptor
        The robot that made it: with ``validate``, the fin count and sample rate are checked
        against it.
    validate
        Check the table (:func:`~dadyn.data.validate.validate_recording`).
    warnings
        Receives the range checks' warnings (see :mod:`dadyn.data.ranges`).
    robot_source
        Where ``descriptor`` comes from (a ``robot.toml``), for messages.

    Returns
    -------
    Recording
        The table as read (columns in file order, a fresh ``RangeIndex``) and its metadata.

    Raises
    ------
    RecordingError
        The table or sidecar is missing, unreadable (corrupt, truncated: the cause is chained)
        or invalid; every problem is listed.
    """
    path = Path(path)
    _table_format(path)
    sidecar = sidecar_path(path)
    errors: list[RecordingError] = []
    try:
        table = _read_table(path)
    except RecordingError as exc:
        errors.append(exc)
    try:
        meta = read_sidecar(sidecar)
    except RecordingError as exc:
        errors.append(exc)
    if len(errors) == 1:
        raise errors[0]
    if errors:
        causes = [e.__cause__ for e in errors if e.__cause__ is not None]
        raise RecordingError([p for e in errors for p in e.issues]) from (
            causes[0] if causes else None
        )
    recording = Recording(meta=meta, table=table)
    if validate:
        problems = validate_recording(
            recording,
            source=str(path),
            descriptor=descriptor,
            sidecar=str(sidecar),
            warnings=warnings,
            robot_source=robot_source,
        )
        if problems:
            raise RecordingError(problems)
    return recording


def write_recording(
    recording: Recording,
    path: Path | str,
    *,
    force: bool = False,
    validate: bool = True,
) -> Path:
    """Write a recording's table (format by suffix) and its sidecar ``<stem>.json``, atomically.

    Both files are first written to temporary files; the table is renamed into place first and
    the sidecar last, so a table whose sidecar exists is complete. The table's index is not
    written.

    Parameters
    ----------
    recording
        The recording.
    path
        The ``.csv`` or ``.parquet`` target; missing parent folders are created.
    force
        Replace existing files. Without it, if either the table or the sidecar exists, nothing
        is written.
    validate
        Refuse to write a recording that :func:`~dadyn.data.validate.validate_recording` finds
        problems in.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    FileExistsError
        The table or sidecar exists and ``force`` is false; the message names them and says
        "pass --force to overwrite".
    RecordingError
        Unsupported suffix, or (with ``validate``) the recording is not canonical.
    """
    path = Path(path)
    kind = _table_format(path)
    sidecar = sidecar_path(path)
    if not force:
        existing = [p for p in (path, sidecar) if p.exists()]
        if existing:
            raise exists_error(*existing)
    if validate:
        problems = validate_recording(recording, source=str(path), sidecar=str(sidecar))
        if problems:
            raise RecordingError(problems)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta_text = recording.meta.model_dump_json(indent=2) + "\n"
    with atomic_path(sidecar, force=force) as meta_tmp, atomic_path(path, force=force) as table_tmp:
        if kind == "csv":
            recording.table.to_csv(table_tmp, index=False)
        else:
            recording.table.to_parquet(table_tmp, index=False, engine="pyarrow")
        meta_tmp.write_text(meta_text, encoding="utf-8")
    return path


def read_recording_folder(
    folder: Path | str,
    *,
    descriptor: RobotDescriptor | None = None,
    validate: bool = True,
    robot_source: str | None = None,
    warnings: list[Issue] | None = None,
) -> list[Recording]:
    """Read every recording in a folder (not its subfolders), sorted by recording id.

    Every ``.csv`` and ``.parquet`` file whose name does not start with a dot is a recording
    table and needs its sidecar. All files are read before anything is raised, so the error
    lists the problems of every file.

    Parameters
    ----------
    folder
        The folder.
    descriptor
        The robot that made the recordings (see :func:`read_recording`).
    validate
        Check every table.
    robot_source
        Where ``descriptor`` comes from (a ``robot.toml``), for messages.
    warnings
        Receives the range checks' warnings (see :mod:`dadyn.data.ranges`); when ``None``,
        each is issued as a :class:`~dadyn.data.ranges.RangeWarning` (the CLI prints it as one
        ``warning:`` line), so that a robot's recordings never lose them.

    Returns
    -------
    list[Recording]
        At least one recording, sorted by ``recording_id``.

    Raises
    ------
    RecordingError
        The folder is missing or holds no tables; a table has no sidecar, or a sidecar is
        shared by two tables; two recordings share a recording id; or any recording fails to
        read or validate.
    """
    folder = Path(folder)
    tables = _folder_tables(folder)
    by_sidecar: dict[Path, list[Path]] = defaultdict(list)
    for table in tables:
        by_sidecar[sidecar_path(table)].append(table)
    problems = [
        Issue(
            str(sidecar),
            None,
            f"sidecar is shared by {' and '.join(p.name for p in owners)}; keep one table per "
            "recording",
        )
        for sidecar, owners in by_sidecar.items()
        if len(owners) > 1
    ]
    recordings: list[tuple[Recording, Path]] = []
    found: list[Issue] = []
    for table in tables:
        if len(by_sidecar[sidecar_path(table)]) > 1:
            continue
        try:
            rec = read_recording(
                table,
                descriptor=descriptor,
                validate=validate,
                warnings=found,
                robot_source=robot_source,
            )
        except RecordingError as exc:
            problems.extend(exc.issues)
        else:
            recordings.append((rec, table))
    problems += _shared_ids(folder, recordings)
    _hand_over(found, warnings)
    if problems:
        raise RecordingError(problems)
    return [rec for rec, _ in sorted(recordings, key=lambda item: item[0].recording_id)]


def _hand_over(found: list[Issue], warnings: list[Issue] | None) -> None:
    """Add the range checks' warnings to ``warnings``, or issue them as warnings."""
    if warnings is not None:
        warnings += found
        return
    for issue in found:
        warn(str(issue), RangeWarning, stacklevel=3)


def _folder_tables(folder: Path) -> list[Path]:
    """The recording tables of a folder, sorted; refuses a missing or empty folder."""
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() else "folder not found"
        raise RecordingError(Issue(str(folder), None, what))
    tables = sorted(
        p
        for p in folder.iterdir()
        if p.is_file() and p.suffix.lower() in TABLE_SUFFIXES and not p.name.startswith(".")
    )
    if not tables:
        raise RecordingError(Issue(str(folder), None, "no recordings (no .csv or .parquet tables)"))
    return tables


def _shared_ids(folder: Path, recordings: list[tuple[Recording, Path]]) -> list[Issue]:
    """One issue per recording id that two tables of the folder use."""
    by_id: dict[str, list[Path]] = defaultdict(list)
    for rec, table in recordings:
        by_id[rec.recording_id].append(table)
    return [
        Issue(
            str(folder),
            None,
            f"recording id {rid!r} is used by {' and '.join(p.name for p in owners)}",
        )
        for rid, owners in by_id.items()
        if len(owners) > 1
    ]
