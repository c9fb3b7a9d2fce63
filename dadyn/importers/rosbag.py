"""ROS 1 and ROS 2 bags, read through rosbags' :class:`~rosbags.highlevel.AnyReader`, and bare
MCAP files, read through :class:`~dadyn.importers.mcap_file.McapFile` the same way.

Topics and what they give (``[rosbag]`` in the mapping):

- ``imu`` (``sensor_msgs/Imu``): gyro and acceleration in the body frame (``flu``, or ``frd``
  turned into it), roll, pitch, yaw (ZYX) from the orientation quaternion. ROS accelerations
  are specific force with gravity; the pipeline rotates them into the heading frame and
  removes gravity as the mapping declares;
- ``pose`` (``geometry_msgs/PoseStamped`` or ``PoseWithCovarianceStamped``): ``pose_x``,
  ``pose_y`` and ``pose_yaw``;
- ``pressure`` (``sensor_msgs/FluidPressure``): absolute pressure;
- ``fins``: an array message (``std_msgs/Float64MultiArray``) with the mapping's layout, or a
  custom message whose fields the mapping names; a custom type is registered from its
  ``.msg`` definition in ``[rosbag.types]`` when the bag does not carry it;
- ``[columns.X] topic = ... field = ...``: any numeric field of any topic.

Messages are timed by their header stamp (the bag time for messages without a header), or by
the bag's receive time with ``stamp = "bag"``.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dadyn.errors import format_loc
from dadyn.importers.checks import Place, check_times
from dadyn.importers.errors import Issue, SourceError
from dadyn.importers.mapping import ImportMapping, RosbagSpec, normalize_msgtype
from dadyn.importers.mcap_file import McapFile
from dadyn.importers.signals import Signal, SourceData, constant_signals, kind_of
from dadyn.importers.tabular import si_values
from dadyn.importers.units import unit_factor

if TYPE_CHECKING:
    from rosbags.highlevel import AnyReader

__all__ = ["bag_paths", "quaternion_to_euler", "read_rosbag", "source_format"]

IMU_TYPE = "sensor_msgs/msg/Imu"
POSE_TYPES = {
    "geometry_msgs/msg/PoseStamped": "pose",
    "geometry_msgs/msg/PoseWithCovarianceStamped": "pose.pose",
}
PRESSURE_TYPE = "sensor_msgs/msg/FluidPressure"
_PART = re.compile(r"(\w+)(?:\[(\d+)\])?")
_LISTED = 30


def quaternion_to_euler(
    x: np.ndarray, y: np.ndarray, z: np.ndarray, w: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ZYX roll, pitch, yaw [rad] of unit quaternions (x, y, z, w), as ROS orders them."""
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def source_format(path: Path) -> str:
    """``"rosbag1"`` for a ``.bag`` file, ``"rosbag2"`` for a ROS 2 bag folder (or one of its
    ``.db3``/``.mcap`` files, beside ``metadata.yaml``), ``"mcap"`` for a bare ``.mcap`` file.

    Raises
    ------
    SourceError
        ``path`` is none of these.
    """
    if path.is_dir():
        return "rosbag2"
    if path.suffix == ".bag":
        return "rosbag1"
    if path.suffix in (".db3", ".mcap") and (path.parent / "metadata.yaml").is_file():
        return "rosbag2"
    if path.suffix == ".mcap":
        return "mcap"
    raise SourceError(
        Issue(
            str(path),
            None,
            "not a ROS bag: give a .bag file (ROS 1), a bag folder with metadata.yaml (ROS 2) "
            "or an .mcap file",
        )
    )


def bag_paths(path: Path) -> list[Path]:
    """What AnyReader opens for a ROS 1 or ROS 2 bag (see :func:`source_format`): the
    ``.bag`` file, or the bag folder."""
    if source_format(path) == "rosbag2" and not path.is_dir():
        return [path.parent]
    return [path]


def _getter(path: str) -> Callable[[Any], Any]:
    steps = [(m[1], int(m[2]) if m[2] else None) for m in map(_PART.fullmatch, path.split("."))]

    def get(msg: Any) -> Any:
        obj = msg
        for name, index in steps:
            obj = getattr(obj, name)
            if index is not None:
                obj = obj[index]
        return obj

    return get


def _fields(obj: Any) -> list[str]:
    return [f for f in getattr(obj, "__dataclass_fields__", {}) if f != "__msgtype__"]


def _field_problem(msg: Any, path: str) -> str | None:
    """Why ``path`` does not name a number in ``msg`` (``None`` if it does)."""
    obj = msg
    for i, part in enumerate(path.split(".")):
        m = _PART.fullmatch(part)
        assert m is not None
        name, index = m[1], m[2]
        if not hasattr(obj, name):
            prefix = ".".join(path.split(".")[:i])
            fields = ", ".join(_fields(obj)) or "none"
            of = f" of {prefix!r}" if prefix else ""
            return f"has no field {name!r}{of}; its fields: {fields}"
        obj = getattr(obj, name)
        if index is not None:
            try:
                obj = obj[int(index)]
            except (IndexError, TypeError):
                size = len(obj) if hasattr(obj, "__len__") else 0
                return f"field {path!r}: {name!r} has {size} values, no index {index}"
    try:
        float(obj)
    except (TypeError, ValueError):
        return f"field {path!r} is not a number (it holds {type(obj).__name__})"
    return None


@dataclass
class _Topic:
    """What to read from one topic, and what was read."""

    topic: str
    expects: list[tuple[str, tuple[str, ...]]] = field(default_factory=list)
    paths: list[str] = field(default_factory=list)
    bag_ns: np.ndarray = field(default_factory=lambda: np.empty(0, np.int64))
    ns: np.ndarray = field(default_factory=lambda: np.empty(0, np.int64))
    values: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    prints: np.ndarray = field(default_factory=lambda: np.empty((0, 1), np.int64))
    msgtype: str = ""

    @property
    def keys(self) -> str:
        """The mapping keys that name this topic, for messages."""
        return " and ".join(dict.fromkeys(k for k, _ in self.expects))

    def add(self, path: str) -> int:
        if path not in self.paths:
            self.paths.append(path)
        return self.paths.index(path)


def _plan(bag: RosbagSpec, mapping: ImportMapping) -> dict[str, _Topic]:
    topics: dict[str, _Topic] = {}

    def topic(name: str, key: str, types: tuple[str, ...] = ()) -> _Topic:
        entry = topics.setdefault(name, _Topic(name))
        entry.expects.append((key, types))
        return entry

    if bag.imu is not None:
        t = topic(bag.imu.topic, "rosbag.imu", (IMU_TYPE,))
        for vec in ("angular_velocity", "linear_acceleration"):
            for axis in "xyz":
                t.add(f"{vec}.{axis}")
        if bag.imu.orientation:
            for axis in "xyzw":
                t.add(f"orientation.{axis}")
    if bag.pose is not None:
        topic(bag.pose.topic, "rosbag.pose", tuple(POSE_TYPES))
    if bag.pressure is not None:
        topic(bag.pressure.topic, "rosbag.pressure", (PRESSURE_TYPE,)).add("fluid_pressure")
    if bag.fins is not None:
        types = (normalize_msgtype(bag.fins.type),) if bag.fins.type else ()
        t = topic(bag.fins.topic, "rosbag.fins", types)
        for path in bag.fins.columns().values():
            t.add(path)
    for name, spec in mapping.columns.items():
        if spec.topic is not None and spec.field is not None:
            topic(spec.topic, format_loc(["columns", name])).add(spec.field)
    return topics


def _typestore(bag: RosbagSpec, ros1: bool) -> Any:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    name = bag.typestore or ("ros1_noetic" if ros1 else "latest")
    store = get_typestore(Stores(name))
    for msgtype, text in bag.types.items():
        if msgtype not in store.fielddefs:
            store.register(get_types_from_msg(text, msgtype))
    return store


def _topics_listing(reader: AnyReader | McapFile) -> str:
    rows = [
        f"{name} ({info.msgtype}, {info.msgcount} messages)"
        for name, info in sorted(reader.topics.items())
    ]
    more = f", ... ({len(rows)} in all)" if len(rows) > _LISTED else ""
    return ", ".join(rows[:_LISTED]) + more if rows else "none"


def _check_topics(
    reader: AnyReader | McapFile, plan: dict[str, _Topic], bag: RosbagSpec, source: str
) -> None:
    from rosbags.typesys import TypesysError, get_types_from_msg

    issues = []
    present = reader.topics
    for name, entry in plan.items():
        info = present.get(name)
        if info is None:
            close = difflib.get_close_matches(name, list(present), n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            issues.append(
                Issue(
                    source,
                    f"topic {name!r}",
                    f"not in the bag (mapped by {entry.keys}){hint} The bag's topics: "
                    f"{_topics_listing(reader)}",
                )
            )
            continue
        entry.msgtype = info.msgtype or ""
        wrong = [
            Issue(source, f"topic {name!r}", f"is {entry.msgtype}, {key} expects {' or '.join(t)}")
            for key, t in entry.expects
            if t and entry.msgtype not in t
        ]
        issues += wrong
        if not wrong and entry.msgtype not in reader.typestore.fielddefs:
            text = bag.types.get(entry.msgtype)
            if text is None:
                issues.append(
                    Issue(
                        source,
                        f"topic {name!r}",
                        f"the bag does not define its type {entry.msgtype}; give its .msg "
                        f'definition in [rosbag.types] ("{entry.msgtype}" = """...""")',
                    )
                )
                continue
            try:
                reader.typestore.register(get_types_from_msg(text, entry.msgtype))
            except TypesysError as exc:
                issues.append(Issue(source, f"rosbag.types.{entry.msgtype!r}", str(exc)))
    if issues:
        raise SourceError(issues)


def _reader_errors() -> tuple[type[Exception], ...]:
    """What rosbags raises for a bag whose chunks or messages are damaged."""
    from rosbags.rosbag1 import ReaderError as Ros1ReaderError
    from rosbags.rosbag2 import ReaderError as Ros2ReaderError
    from rosbags.serde import SerdeError

    return (Ros1ReaderError, Ros2ReaderError, SerdeError)


def _messages(
    reader: AnyReader | McapFile, connections: list[Any], place: Place
) -> Iterator[tuple[int, bytes, Any]]:
    """The topic's messages as (bag time, raw bytes, deserialized message).

    A damaged bag (a chunk cut short or overwritten mid-file) becomes a :class:`SourceError`
    naming the topic and the first message that could not be read.
    """
    damaged = _reader_errors()
    i = 0
    try:
        for conn, when, raw in reader.messages(connections):
            yield when, raw, reader.deserialize(raw, conn.msgtype)
            i += 1
    except damaged as exc:
        raise SourceError(
            place.issue(
                f"the file is damaged and cannot be read from here on ({str(exc).rstrip('.')}); "
                "copy it from the robot again, or cut the damaged part off with a bag tool "
                "(rosbag filter)",
                i,
            )
        ) from exc


def _read_topic(reader: AnyReader | McapFile, entry: _Topic, stamp: str, source: str) -> list[str]:
    """Fill ``entry`` with the topic's times and field values; return warnings."""
    connections = [c for c in reader.connections if c.topic == entry.topic]
    place = Place(source, f"topic {entry.topic!r}", "message")
    pose_prefix = POSE_TYPES.get(entry.msgtype)
    if pose_prefix is not None:
        for path in ("position.x", "position.y", *(f"orientation.{a}" for a in "xyzw")):
            entry.add(f"{pose_prefix}.{path}")
    getters = [_getter(p) for p in entry.paths]
    bag_ns: list[int] = []
    ns: list[int] = []
    rows: list[list[float]] = []
    prints: list[int] = []
    has_header: bool | None = None
    for i, (when, raw, msg) in enumerate(_messages(reader, connections, place)):
        if has_header is None:
            has_header = hasattr(msg, "header") and hasattr(msg.header, "stamp")
            problems = [p for path in entry.paths if (p := _field_problem(msg, path))]
            if problems:
                raise SourceError([place.issue(f"({entry.msgtype}) {p}", i) for p in problems])
        try:
            rows.append([float(g(msg)) for g in getters])
        except (IndexError, AttributeError, TypeError, ValueError) as exc:
            problem = next((p for path in entry.paths if (p := _field_problem(msg, path))), None)
            raise SourceError(place.issue(problem or str(exc), i)) from exc
        bag_ns.append(when)
        if has_header:
            st = msg.header.stamp
            ns.append(st.sec * 1_000_000_000 + st.nanosec)
        prints.append(hash(bytes(raw)))
    if not rows:
        raise SourceError(place.issue("has no messages"))
    entry.bag_ns = np.asarray(bag_ns, dtype=np.int64)
    entry.values = np.asarray(rows, dtype=np.float64)
    warnings = []
    if stamp == "bag":
        entry.ns = entry.bag_ns
    elif not has_header:
        entry.ns = entry.bag_ns
        warnings.append(
            f"topic {entry.topic!r} ({entry.msgtype}) has no header: its messages are timed by "
            "the bag's receive time"
        )
    else:
        entry.ns = np.asarray(ns, dtype=np.int64)
        if not entry.ns.any():
            entry.ns = entry.bag_ns
            warnings.append(
                f"topic {entry.topic!r}: header stamps are all zero; the bag's receive time is used"
            )
    entry.prints = np.asarray(prints, dtype=np.int64)[:, None]
    return warnings


def _frd_to_flu(values: np.ndarray) -> np.ndarray:
    return values * np.array([1.0, -1.0, -1.0])


def _read_plan(path: Path, plan: dict[str, _Topic], bag: RosbagSpec) -> tuple[str, list[str]]:
    """Fill every planned topic from the bag or MCAP file; return its format and warnings."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    source = str(path)
    fmt = source_format(path)
    what = "MCAP file" if fmt == "mcap" else "bag"
    warnings: list[str] = []
    try:
        reader: AnyReader | McapFile
        if fmt == "mcap":
            reader = McapFile(path, _typestore(bag, ros1=False))
        else:
            reader = AnyReader(bag_paths(path), default_typestore=_typestore(bag, fmt == "rosbag1"))
        with reader:
            if isinstance(reader, McapFile):
                reader.check_decodable(plan)
            _check_topics(reader, plan, bag, source)
            for entry in plan.values():
                warnings += _read_topic(reader, entry, bag.stamp, source)
    except AnyReaderError as exc:
        raise SourceError(Issue(source, None, f"cannot read the {what}: {exc}")) from exc
    except (OSError, KeyError, ValueError) as exc:
        if isinstance(exc, SourceError):
            raise
        raise SourceError(
            Issue(source, None, f"cannot read the {what}: {type(exc).__name__}: {exc}")
        ) from exc
    return fmt, warnings


def _makers(
    plan: dict[str, _Topic], origin_ns: int, mapping: ImportMapping, source: str
) -> tuple[dict[str, _Maker], dict[str, int], list[str]]:
    """Check each topic's times; a signal maker per topic over its kept messages, the
    messages dropped by reason, and the warnings."""
    errors: list[Issue] = []
    warnings: list[str] = []
    dropped_rows: dict[str, int] = {}
    makers: dict[str, _Maker] = {}
    for name, entry in plan.items():
        place = Place(source, f"topic {name!r}", "message")
        t_all = (entry.ns - origin_ns) * 1e-9
        check = check_times(t_all, entry.prints, place)
        errors += check.errors
        warnings += check.warnings
        for reason, count in check.dropped.items():
            dropped_rows[reason] = dropped_rows.get(reason, 0) + count
        rows = np.flatnonzero(check.keep)
        makers[name] = _Maker(entry, rows, t_all[rows], place, source, mapping.max_gap)
    if errors:
        raise SourceError(errors)
    return makers, dropped_rows, warnings


def _topic_signals(
    name: str, entry: _Topic, make: _Maker, bag: RosbagSpec, mapping: ImportMapping
) -> list[Signal]:
    """The canonical signals one topic gives (IMU, pose, pressure, fins, mapped fields)."""
    signals: list[Signal] = []
    col = {p: entry.values[make.rows, i] for i, p in enumerate(entry.paths)}
    if bag.imu is not None and name == bag.imu.topic:
        signals += _imu_signals(bag, col, make)
    if bag.pose is not None and name == bag.pose.topic:
        prefix = POSE_TYPES[entry.msgtype]
        x, y = col[f"{prefix}.position.x"], col[f"{prefix}.position.y"]
        _, _, yaw = quaternion_to_euler(*(col[f"{prefix}.orientation.{a}"] for a in "xyzw"))
        signals += [
            make("pose_x", x, f"{prefix}.position.x"),
            make("pose_y", y, f"{prefix}.position.y"),
            make("pose_yaw", yaw, f"{prefix}.orientation (yaw)"),
        ]
    if bag.pressure is not None and name == bag.pressure.topic:
        factor = unit_factor("Pa", bag.pressure.unit)
        signals.append(make("pressure", col["fluid_pressure"] * factor, "fluid_pressure"))
    if bag.fins is not None and name == bag.fins.topic:
        angle = math.pi / 180.0 if bag.fins.unit == "deg" else 1.0
        for column, path_ in bag.fins.columns().items():
            scale = 1.0 if column.endswith("freq") else angle
            hint = 'set unit = "deg" in [rosbag.fins]'
            signals.append(make(column, col[path_] * scale, path_, hint))
    for column, spec in mapping.columns.items():
        if spec.topic == name and spec.field is not None:
            values = si_values(column, spec, col[spec.field])
            hint = f'set unit = "deg" in [columns.{column}]'
            signals.append(make(column, values, spec.field, hint, spec.max_gap))
    return signals


def read_rosbag(path: Path, mapping: ImportMapping) -> SourceData:
    """Read the mapped topics of a ROS 1 or ROS 2 bag, or a bare MCAP file, into SI signals.

    Raises
    ------
    SourceError
        The bag cannot be opened; a mapped topic is absent (the bag's topics are listed) or
        of another type, or (MCAP) holds messages dadyn cannot decode; a field is missing or
        not a number; a custom type is not defined; time stamps go back or repeat with other
        content; the IMU gives no orientation.
    """
    source = str(path)
    bag = mapping.rosbag
    assert bag is not None
    plan = _plan(bag, mapping)
    fmt, warnings = _read_plan(path, plan, bag)
    origin_ns = min(int(e.ns.min()) for e in plan.values())
    makers, dropped_rows, time_warnings = _makers(plan, origin_ns, mapping, source)
    warnings += time_warnings
    signals: list[Signal] = []
    for name, entry in plan.items():
        signals += _topic_signals(name, entry, makers[name], bag, mapping)
    signals += constant_signals(mapping, source, np.zeros(1), np.zeros(1, np.int64), 0)
    first = min(float(m.time[0]) for m in makers.values() if m.time.size)
    last = max(float(m.time[-1]) for m in makers.values() if m.time.size)
    return SourceData(
        path=path,
        format=fmt,
        signals=signals,
        rows_in=sum(e.values.shape[0] for e in plan.values()),
        duration_in=last - first,
        time_origin=origin_ns * 1e-9,
        dropped_rows=dropped_rows,
        warnings=warnings,
        origin_ns=origin_ns,
    )


@dataclass
class _Maker:
    """Makes the signals of one topic (its kept messages, their times and places)."""

    entry: _Topic
    rows: np.ndarray
    time: np.ndarray
    timebase: Place
    source: str
    max_gap: float

    def __call__(
        self,
        column: str,
        values: np.ndarray,
        what: str,
        hint: str = "",
        max_gap: float | None = None,
    ) -> Signal:
        topic = self.entry.topic
        return Signal(
            name=column,
            kind=kind_of(column),
            time=self.time,
            values=values,
            source=f"{topic} {what}",
            place=Place(self.source, f"topic {topic!r} field {what}", "message"),
            timebase=self.timebase,
            rows=self.rows,
            samples_in=self.entry.values.shape[0],
            dropped_in=self.entry.values.shape[0] - self.rows.size,
            max_gap=max_gap or self.max_gap,
            unit_hint=hint,
        )


def _imu_signals(bag: RosbagSpec, col: dict[str, np.ndarray], signal: _Maker) -> list[Signal]:
    imu = bag.imu
    assert imu is not None
    gyro = np.column_stack([col[f"angular_velocity.{a}"] for a in "xyz"])
    acc = np.column_stack([col[f"linear_acceleration.{a}"] for a in "xyz"])
    if imu.frame == "frd":
        gyro, acc = _frd_to_flu(gyro), _frd_to_flu(acc)
    out = [signal(f"gyro_{a}", gyro[:, i], f"angular_velocity.{a}") for i, a in enumerate("xyz")]
    out += [signal(f"acc_{a}", acc[:, i], f"linear_acceleration.{a}") for i, a in enumerate("xyz")]
    if imu.orientation:
        quat = [col[f"orientation.{a}"] for a in "xyzw"]
        norm = np.sqrt(sum(q * q for q in quat))
        if not (norm > 0.5).any():
            raise SourceError(
                signal.timebase.issue(
                    "orientation is all zeros (the IMU gives no attitude); set orientation = "
                    "false in [rosbag.imu] and map roll, pitch and yaw from another topic"
                )
            )
        quat = [q / np.where(norm > 0, norm, np.nan) for q in quat]
        roll, pitch, yaw = quaternion_to_euler(*quat)
        if imu.frame == "frd":
            pitch, yaw = -pitch, -yaw
        out += [
            signal("roll", roll, "orientation (roll)"),
            signal("pitch", pitch, "orientation (pitch)"),
            signal("yaw", yaw, "orientation (yaw)"),
        ]
    return out
