"""The import mapping: a TOML file that takes a lab's columns, or ROS topics and fields, to the
canonical recording.

The model is strict (unknown keys are errors, with a "did you mean"); :func:`load_mapping`
adds the checks pydantic cannot make alone (canonical column names, units that fit the column,
every required column given once) and reports each problem at its TOML key path::

    maps/lab.toml: columns.roll.unit: 'degree' is not an angle unit; use one of: rad, deg, mrad

See ``docs/importing.md`` for the format, with examples.
"""

from __future__ import annotations

import difflib
import re
import tomllib
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from dadyn.data.label_mode import LabelMode
from dadyn.data.recording import Split
from dadyn.data.schema import (
    FIN_FREQ_COLUMN,
    LABEL_COLUMNS,
    POSE_COLUMNS,
    SENSOR_COLUMNS,
    column_role,
    fin_indices,
    known_columns,
    parse_fin_column,
)
from dadyn.errors import format_loc
from dadyn.importers.errors import Issue, MappingError, validation_issues
from dadyn.importers.units import TIME_UNITS, dimension_of, unit_factor
from dadyn.robot import G0

__all__ = [
    "AccelerationSpec",
    "ChecksSpec",
    "ColumnSpec",
    "FinsTopic",
    "ImportMapping",
    "ImuTopic",
    "LabelSpec",
    "PoseTopic",
    "PressureTopic",
    "RosbagSpec",
    "SourceKind",
    "TimeSpec",
    "load_mapping",
    "normalize_msgtype",
]

SourceKind = Literal["tabular", "rosbag"]

FIELD_PATH = re.compile(r"[A-Za-z_]\w*(\[\d+\])?(\.[A-Za-z_]\w*(\[\d+\])?)*")
"""A message field path: ``data[2]``, ``pose.position.x``, ``amplitude[0]``."""

IMU_COLUMNS: tuple[str, ...] = ("gyro_x", "gyro_y", "gyro_z", "acc_x", "acc_y", "acc_z")
ATTITUDE_COLUMNS: tuple[str, ...] = ("roll", "pitch", "yaw")
FIN_ANGLE_FIELDS = ("amp", "offset")


class _Model(BaseModel):
    """Strict: a TOML value of another type is refused, never converted (``true`` is not 1,
    ``"50"`` is not 50); an integer stands for a float."""

    model_config = ConfigDict(frozen=True, extra="forbid", populate_by_name=True, strict=True)


def normalize_msgtype(name: str) -> str:
    """``sensor_msgs/Imu`` (ROS 1 spelling) → ``sensor_msgs/msg/Imu`` (as rosbags names it)."""
    parts = name.strip().split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return name.strip()


class ColumnSpec(_Model):
    """Where one canonical column comes from, and how its values become SI.

    Exactly one source: ``from`` (a CSV/Parquet column), ``topic`` with ``field`` (a numeric
    field of a ROS message) or ``value`` (a constant). The SI value is
    ``(raw · scale + offset) · factor(unit)``, then ``convert`` if given.
    """

    source: str | None = Field(default=None, alias="from", description="source column")
    topic: str | None = Field(default=None, description="ROS topic (rosbag imports)")
    field: str | None = Field(default=None, description="message field path, e.g. 'data[2]'")
    value: float | None = Field(default=None, allow_inf_nan=False, description="a constant")
    unit: str | None = Field(default=None, description="unit of the raw values (default SI)")
    scale: float = Field(default=1.0, allow_inf_nan=False)
    offset: float = Field(default=0.0, allow_inf_nan=False)
    convert: Literal["depth_to_pressure"] | None = Field(
        default=None, description="depth [m, positive down] → absolute pressure [Pa]"
    )
    water_density: float = Field(default=1000.0, gt=0, description="ρ [kg/m³] (conversion)")
    atmospheric_pressure: float = Field(default=101_325.0, gt=0, description="p_atm [Pa]")
    max_gap: float | None = Field(
        default=None, gt=0, description="longest gap bridged in this column [s]"
    )

    def describe(self) -> str:
        """The source in words, for reports: ``gx [deg/s]``, ``/imu data[2]``, ``= 1.0``."""
        if self.value is not None:
            return f"= {self.value:g}"
        text = self.source if self.source is not None else f"{self.topic} {self.field}"
        extra = [f"[{self.unit}]"] if self.unit else []
        if self.scale != 1.0 or self.offset != 0.0:
            extra.append(f"×{self.scale:g}{self.offset:+g}")
        if self.convert:
            extra.append(self.convert.replace("_", " "))
        return " ".join([str(text), *extra])


class TimeSpec(_Model):
    """The time column of a CSV/Parquet log."""

    column: str = Field(default="time", description="source column holding the time stamps")
    unit: str = Field(default="s", description=f"one of {', '.join(TIME_UNITS)}")


class AccelerationSpec(_Model):
    """What mapped accelerations hold, so the importer can make them canonical.

    Canonical accelerations have gravity removed and lie in the gravity-aligned heading frame;
    body-frame readings are rotated with the recording's roll and pitch.
    """

    gravity: Literal["included", "removed"] = "removed"
    frame: Literal["heading", "body"] = "heading"
    g: float = Field(default=G0, gt=0, description="gravity [m/s²]")


class LabelSpec(_Model):
    """Labels: mapped, or derived from poses (``mode = "poses"``,
    :func:`dadyn.data.labels.labels_from_poses`) or from poses fused with the IMU
    (``mode = "fused"``, :func:`dadyn.data.fused_labels.fused_labels`)."""

    required: bool = Field(
        default=True, description="a recording whose labels are all NaN is an error"
    )
    from_poses: bool = Field(default=True, description="derive vx, vy, wz when not mapped")
    mode: LabelMode = Field(
        default="poses", description="how labels are derived: poses (camera only) or fused"
    )
    median_window: int = Field(default=7, ge=1)
    smoothing_window: float = Field(default=0.5, gt=0)
    max_gap: float = Field(default=0.25, gt=0)
    outlier_threshold: float = Field(default=5.0, gt=0)
    bias_window: float = Field(
        default=30.0, gt=0, description="fused: window of the gyro-bias fit [s]"
    )
    accelerometer: bool = Field(
        default=True, description="fused: the fast part of vx, vy from the accelerometer"
    )

    def params(self) -> dict[str, object]:
        """The keyword arguments of :func:`dadyn.data.fused_labels.labels_from_table`."""
        return self.model_dump(exclude={"required", "from_poses"})


class ChecksSpec(_Model):
    """Plausibility checks of the input."""

    degrees: bool = Field(default=True, description="refuse angles that look like degrees")
    stuck_seconds: float = Field(
        default=2.0, gt=0, description="warn when a sensor repeats one value this long [s]"
    )


class ImuTopic(_Model):
    """A ``sensor_msgs/Imu`` topic: gyro, acceleration and (optionally) attitude.

    ROS accelerations are body-frame specific force, gravity included (REP 145); the importer
    rotates them into the heading frame with the attitude and removes gravity.
    """

    topic: str
    frame: Literal["flu", "frd"] = Field(
        description="body axes of the message: flu (x fwd, y left, z up; REP 103) or frd"
    )
    gravity: Literal["included", "removed"] = Field(
        description="whether linear_acceleration includes gravity (ROS: included)"
    )
    orientation: bool = Field(default=True, description="roll, pitch, yaw from the quaternion")
    g: float = Field(default=G0, gt=0, description="gravity [m/s²]")


class PoseTopic(_Model):
    """A ``geometry_msgs/PoseStamped`` (or ``PoseWithCovarianceStamped``) topic."""

    topic: str


class PressureTopic(_Model):
    """A ``sensor_msgs/FluidPressure`` topic (absolute pressure)."""

    topic: str
    unit: str = Field(default="Pa", description="unit of fluid_pressure (ROS: Pa)")


class FinsTopic(_Model):
    """The fin command topic: an array message with a layout, or named fields.

    ``layout`` names the canonical column of each element of the array ``field`` (``""`` skips
    one); ``fields`` maps canonical columns to field paths of a custom message.
    """

    topic: str
    type: str | None = Field(default=None, description="expected message type")
    field: str = Field(default="data", description="the array field that layout indexes")
    layout: list[str] | None = None
    fields: dict[str, str] | None = None
    unit: Literal["rad", "deg"] = Field(default="rad", description="unit of amp and offset")

    def columns(self) -> dict[str, str]:
        """Canonical column → field path."""
        if self.layout is not None:
            return {c: f"{self.field}[{i}]" for i, c in enumerate(self.layout) if c}
        return dict(self.fields or {})


class RosbagSpec(_Model):
    """Topics of a ROS 1 or ROS 2 bag."""

    stamp: Literal["header", "bag"] = Field(
        default="header",
        description="time of a message: its header stamp (bag time if it has no header), "
        "or the time the bag recorded it",
    )
    typestore: str | None = Field(
        default=None,
        description="rosbags type store for bags without definitions (default ros1_noetic "
        "or latest)",
    )
    types: dict[str, str] = Field(
        default_factory=dict,
        description="custom message types: name → .msg definition, or a .msg file path",
    )
    imu: ImuTopic | None = None
    pose: PoseTopic | None = None
    pressure: PressureTopic | None = None
    fins: FinsTopic | None = None


class ImportMapping(_Model):
    """How one lab's logs become canonical recordings."""

    robot: str | None = Field(default=None, description="robot name for the sidecar")
    split: Split | None = Field(default=None, description="split hint (train/val/test)")
    sample_rate: float = Field(gt=0, allow_inf_nan=False, description="output rate [Hz]")
    max_gap: float = Field(
        default=0.25, gt=0, description="longest gap in a sensor signal that is bridged [s]"
    )
    anti_alias: bool = Field(
        default=True, description="low-pass continuous signals before downsampling them"
    )
    time: TimeSpec = TimeSpec()
    columns: dict[str, ColumnSpec] = Field(default_factory=dict)
    acceleration: AccelerationSpec = AccelerationSpec()
    labels: LabelSpec = LabelSpec()
    checks: ChecksSpec = ChecksSpec()
    rosbag: RosbagSpec | None = None

    @field_validator("columns", mode="before")
    @classmethod
    def _shorthand(cls, value: object) -> object:
        if isinstance(value, dict):
            return {k: {"from": v} if isinstance(v, str) else v for k, v in value.items()}
        return value

    def outputs(self, kind: SourceKind) -> dict[str, str]:
        """Canonical column → the mapping key that gives it, for a ``kind`` import."""
        out: dict[str, str] = {}
        for name, where in self._sources(kind):
            out.setdefault(name, where)
        return out

    def _sources(self, kind: SourceKind) -> list[tuple[str, str]]:
        """(canonical column, mapping key) for every source, duplicates kept."""
        found: list[tuple[str, str]] = []
        columns = [(name, format_loc(["columns", name])) for name in self.columns]
        bag = self.rosbag
        if kind != "rosbag" or bag is None:
            return columns
        if bag.imu is not None:
            names = IMU_COLUMNS + (ATTITUDE_COLUMNS if bag.imu.orientation else ())
            found += [(n, "rosbag.imu") for n in names]
        if bag.pose is not None:
            found += [(n, "rosbag.pose") for n in POSE_COLUMNS]
        if bag.pressure is not None:
            found.append(("pressure", "rosbag.pressure"))
        if bag.fins is not None:
            if bag.fins.layout is not None:
                found += [
                    (c, f"rosbag.fins.layout[{i}]") for i, c in enumerate(bag.fins.layout) if c
                ]
            else:
                found += [
                    (c, format_loc(["rosbag", "fins", "fields", c])) for c in bag.fins.fields or {}
                ]
        return found + columns

    def problems(self, kind: SourceKind) -> list[tuple[str, str]]:
        """(key path, message) for each way the mapping cannot serve a ``kind`` import."""
        found: list[tuple[str, str]] = []
        vocabulary = known_columns(max([4, *fin_indices(self.outputs(kind))]))
        if self.time.unit not in TIME_UNITS:
            found.append(
                (
                    "time.unit",
                    f"{self.time.unit!r} is not a time unit; use one of: {', '.join(TIME_UNITS)}",
                )
            )
        for name, spec in self.columns.items():
            found += _column_problems(name, spec, kind, vocabulary)
        if kind == "rosbag":
            found += _rosbag_problems(self.rosbag, vocabulary)
        found += _coverage_problems(self, kind)
        return found


def _unknown_column(name: str, vocabulary: list[str]) -> str:
    close = difflib.get_close_matches(name, vocabulary, n=1, cutoff=0.6)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"{name!r} is not a canonical column{hint}"


def _column_problems(
    name: str, spec: ColumnSpec, kind: SourceKind, vocabulary: list[str]
) -> list[tuple[str, str]]:
    key = format_loc(["columns", name])
    if column_role(name) is None or name == "time":
        what = "the time comes from [time]" if name == "time" else _unknown_column(name, vocabulary)
        return [(key, what)]
    found = []
    if kind == "tabular" and spec.topic is not None:
        found.append((f"{key}.topic", "a CSV or Parquet log has no topics; give 'from' = column"))
    if kind == "rosbag" and spec.source is not None:
        found.append((f"{key}.from", "a bag has no columns; give 'topic' and 'field'"))
    if sum(x is not None for x in (spec.source, spec.topic, spec.value)) != 1:
        found.append(
            (
                key,
                "give exactly one of 'from' (a column), 'topic' with 'field' (a ROS message "
                "field) or 'value' (a constant)",
            )
        )
    if (spec.topic is None) != (spec.field is None):
        found.append((key, "'topic' and 'field' go together"))
    if spec.field is not None and not FIELD_PATH.fullmatch(spec.field):
        found.append(
            (
                f"{key}.field",
                f"{spec.field!r} is not a field path such as 'data[2]' or 'pose.position.x'",
            )
        )
    if spec.convert == "depth_to_pressure" and name != "pressure":
        found.append((f"{key}.convert", "depth_to_pressure gives the 'pressure' column only"))
    try:
        unit_factor(dimension_of(name, spec.convert), spec.unit)
    except ValueError as exc:
        found.append((f"{key}.unit", f"{exc} (for {name})"))
    return found


def _rosbag_problems(bag: RosbagSpec | None, vocabulary: list[str]) -> list[tuple[str, str]]:
    if bag is None:
        return [("rosbag", "a bag import needs a [rosbag] table naming its topics")]
    found: list[tuple[str, str]] = []
    if bag.typestore is not None:
        from rosbags.typesys import Stores

        names = [s.value for s in Stores]
        if bag.typestore not in names:
            found.append(
                (
                    "rosbag.typestore",
                    f"{bag.typestore!r} is not a rosbags type store; use one "
                    f"of: {', '.join(names)}",
                )
            )
    if bag.pressure is not None:
        try:
            unit_factor("Pa", bag.pressure.unit)
        except ValueError as exc:
            found.append(("rosbag.pressure.unit", str(exc)))
    fins = bag.fins
    if fins is not None:
        if (fins.layout is None) == (fins.fields is None):
            found.append(("rosbag.fins", "give either 'layout' (an array message) or 'fields'"))
        for i, name in enumerate(fins.layout or []):
            if name and (parse_fin_column(name) is None and name != FIN_FREQ_COLUMN):
                found.append((f"rosbag.fins.layout[{i}]", _fin_column(name, vocabulary)))
        for name, path in (fins.fields or {}).items():
            if parse_fin_column(name) is None and name != FIN_FREQ_COLUMN:
                found.append(
                    (format_loc(["rosbag", "fins", "fields", name]), _fin_column(name, vocabulary))
                )
            if not FIELD_PATH.fullmatch(path):
                found.append(
                    (
                        format_loc(["rosbag", "fins", "fields", name]),
                        f"{path!r} is not a field path such as 'amplitude[0]'",
                    )
                )
        if not FIELD_PATH.fullmatch(fins.field):
            found.append(("rosbag.fins.field", f"{fins.field!r} is not a field path"))
    return found


def _fin_column(name: str, vocabulary: list[str]) -> str:
    close = difflib.get_close_matches(name, vocabulary, n=1, cutoff=0.6)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"{name!r} is not a fin column (fin{{i}}_amp, fin{{i}}_offset, fin_freq){hint}"


def _coverage_problems(mapping: ImportMapping, kind: SourceKind) -> list[tuple[str, str]]:
    found: list[tuple[str, str]] = []
    first: dict[str, str] = {}
    for name, where in mapping._sources(kind):
        if name in first:
            found.append((where, f"{name!r} is also given by {first[name]}; keep one"))
        else:
            first[name] = where
    given = set(first)
    missing = [c for c in SENSOR_COLUMNS[1:] if c not in given]
    fins = fin_indices(given)
    if not fins:
        missing.append("fin1_amp, fin1_offset, ... (one pair per fin)")
    for i in range(1, (fins[-1] if fins else 0) + 1):
        missing += [f"fin{i}_{f}" for f in FIN_ANGLE_FIELDS if f"fin{i}_{f}" not in given]
    per_fin = [f"fin{i}_freq" for i in range(1, (fins[-1] if fins else 0) + 1)]
    if FIN_FREQ_COLUMN in given and any(c in given for c in per_fin):
        found.append(("columns", "give fin_freq or fin{i}_freq for every fin, not both"))
    elif FIN_FREQ_COLUMN not in given:
        absent = [c for c in per_fin if c not in given]
        if not any(c in given for c in per_fin):
            missing.append("fin_freq (or fin{i}_freq for every fin)")
        else:
            missing += absent
    if missing:
        found.append(("(top level)", "no source for the required column(s): " + ", ".join(missing)))
    for group, what in ((LABEL_COLUMNS, "labels"), (POSE_COLUMNS, "poses")):
        have = [c for c in group if c in given]
        if have and len(have) != len(group):
            lacking = ", ".join(c for c in group if c not in given)
            found.append(("(top level)", f"{what} need all of {', '.join(group)}; map {lacking}"))
    return found


def _read_types(mapping: ImportMapping, folder: Path, source: str) -> tuple[ImportMapping, list]:
    """Replace ``.msg`` file paths in ``rosbag.types`` by their text; check each definition."""
    bag = mapping.rosbag
    if bag is None or not bag.types:
        return mapping, []
    from rosbags.typesys import TypesysError, get_types_from_msg

    issues: list[Issue] = []
    texts: dict[str, str] = {}
    for name, text in bag.types.items():
        where = f"rosbag.types.{name!r}"
        if text.strip().endswith(".msg") and "\n" not in text.strip():
            path = folder / text.strip()
            try:
                text = path.read_text(encoding="utf-8")
            except OSError as exc:
                issues.append(Issue(source, where, f"cannot read {path}: {exc.strerror}"))
                continue
        try:
            get_types_from_msg(text, normalize_msgtype(name))
        except TypesysError as exc:
            issues.append(
                Issue(source, where, f"not a valid .msg definition: {str(exc).splitlines()[0]}")
            )
        texts[normalize_msgtype(name)] = text
    updated = bag.model_copy(update={"types": texts})
    return mapping.model_copy(update={"rosbag": updated}), issues


def parse_mapping(
    text: str, *, source: str, kind: SourceKind | None = None, folder: Path | None = None
) -> ImportMapping:
    """Parse and check mapping TOML text (see :func:`load_mapping`)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MappingError(Issue(source, None, f"not valid TOML: {exc}")) from exc
    try:
        mapping = ImportMapping.model_validate(data)
    except ValidationError as exc:
        raise MappingError(validation_issues(exc, source, ImportMapping)) from exc
    mapping, issues = _read_types(mapping, folder or Path("."), source)
    if kind is not None:
        issues += [Issue(source, where, msg) for where, msg in mapping.problems(kind)]
    if issues:
        raise MappingError(issues)
    return mapping


def load_mapping(path: Path | str, kind: SourceKind | None = None) -> ImportMapping:
    """Read a mapping file and check it for a ``kind`` import (structure only when ``None``).

    Raises
    ------
    MappingError
        The file is missing, not TOML, or invalid; every problem is listed at its key path,
        e.g. ``"lab.toml: columns.roll.frm: Extra inputs are not permitted (did you mean
        'from'?)"``.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise MappingError(
            Issue(str(path), None, f"cannot read the mapping: {exc.strerror}")
        ) from exc
    return parse_mapping(text, source=str(path), kind=kind, folder=path.parent)
