"""Lab logs and ROS bags with a known truth, for the importer tests and benchmarks.

The truth is canonical (SI, body frame x fwd / y left / z up, accelerations in the heading
frame with gravity removed); the logs hold it the way labs do: degrees, g, depth in metres,
milliseconds, camera frames at their own rate, and ROS IMU messages with the body-frame
specific force (gravity included) and an orientation quaternion.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from dadyn.robot import G0

G = G0
FIN_MSG = "float64[] amplitude\nfloat64[] offset\nfloat64 frequency\n"
FIN_TYPE = "lab_msgs/msg/FinCommand"


class Truth:
    """Canonical signals as functions of time (seconds from the log's start)."""

    def roll(self, t: np.ndarray) -> np.ndarray:
        return 0.08 * np.sin(0.5 * t)

    def pitch(self, t: np.ndarray) -> np.ndarray:
        return 0.05 * np.cos(0.3 * t)

    def yaw(self, t: np.ndarray) -> np.ndarray:
        return 1.2 * np.sin(0.2 * t)

    def gyro(self, t: np.ndarray) -> np.ndarray:
        """Body rates; gyro_z is the yaw rate (roll and pitch stay small)."""
        return np.column_stack(
            [0.2 * np.sin(0.7 * t), 0.1 * np.sin(0.4 * t), 0.24 * np.cos(0.2 * t)]
        )

    def acc(self, t: np.ndarray) -> np.ndarray:
        return np.column_stack(
            [0.3 * np.cos(0.7 * t), 0.2 * np.sin(0.4 * t), 0.1 * np.cos(0.2 * t)]
        )

    def depth(self, t: np.ndarray) -> np.ndarray:
        return 1.0 + 0.1 * np.sin(0.1 * t)

    def pose(self, t: np.ndarray) -> np.ndarray:
        return np.column_stack([0.1 * t, 0.05 * t, 0.02 * t])

    def fins(self, t: np.ndarray, seed: int = 0) -> np.ndarray:
        """(N, 9): amp1, off1, ..., amp4, off4 [rad] changing every 2 s, and freq [Hz].

        Fins 1 and 2 are lateral (offsets within ±1.5 rad), fins 3 and 4 vertical (offsets
        within ±0.04 rad, inside the ±0.05 rad of the built-in robots' vertical fins).
        """
        rng = np.random.default_rng(seed)
        k = np.floor(t / 2.0).astype(int)
        spans = [(0.2, 0.8), (-1.5, 1.5), (0.2, 0.8), (-1.5, 1.5)]
        spans += [(0.2, 0.8), (-0.04, 0.04), (0.2, 0.8), (-0.04, 0.04)]
        table = np.column_stack(
            [rng.uniform(lo, hi, 1000) for lo, hi in spans] + [np.full(1000, 1.5)]
        )
        return table[k]


TRUTH = Truth()


def pressure(t: np.ndarray) -> np.ndarray:
    """Absolute pressure of the truth's depth (fresh water)."""
    return 101_325.0 + 1000.0 * G * TRUTH.depth(t)


def lab_log(
    n: int = 2000, rate: float = 100.0, *, seed: int = 0, t0_ms: float = 5000.0
) -> pd.DataFrame:
    """A lab CSV/Parquet log: ms time stamps, degrees, g, depth, camera at a third of the rate."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    d: dict[str, np.ndarray | float] = {"t_ms": t0_ms + 1000.0 * t}
    d["roll_deg"] = np.degrees(TRUTH.roll(t))
    d["pitch_deg"] = np.degrees(TRUTH.pitch(t))
    d["yaw_deg"] = np.degrees(TRUTH.yaw(t))
    gyro, acc = TRUTH.gyro(t), TRUTH.acc(t)
    for j, a in enumerate("xyz"):
        d[f"g{a}"] = np.degrees(gyro[:, j]) + rng.normal(0, 1e-3, n)
        d[f"a{a}"] = acc[:, j] / G + rng.normal(0, 1e-6, n)
    d["depth_m"] = TRUTH.depth(t)
    fins = TRUTH.fins(t, seed)
    for i in range(4):
        d[f"s{i + 1}_amp"] = np.degrees(fins[:, 2 * i])
        d[f"s{i + 1}_off"] = np.degrees(fins[:, 2 * i + 1])
    d["freq_hz"] = fins[:, 8]
    cam = (np.arange(n) % 3) == 0
    pose = TRUTH.pose(t)
    for j, c in enumerate(("cam_x", "cam_y", "cam_yaw")):
        d[c] = np.where(cam, pose[:, j], np.nan)
    return pd.DataFrame(d)


FIN_COLUMNS = "\n".join(
    f'fin{i} = {{ from = "s{i}_{f}", unit = "deg" }}'.replace(f"fin{i} =", f"fin{i}_{g} =")
    for i in range(1, 5)
    for f, g in (("amp", "amp"), ("off", "offset"))
)

LAB_MAPPING = f"""
robot = "labbot"
sample_rate = 50.0
split = "train"

[time]
column = "t_ms"
unit = "ms"

[columns]
roll = {{ from = "roll_deg", unit = "deg" }}
pitch = {{ from = "pitch_deg", unit = "deg" }}
yaw = {{ from = "yaw_deg", unit = "deg" }}
gyro_x = {{ from = "gx", unit = "deg/s" }}
gyro_y = {{ from = "gy", unit = "deg/s" }}
gyro_z = {{ from = "gz", unit = "deg/s" }}
acc_x = {{ from = "ax", unit = "g" }}
acc_y = {{ from = "ay", unit = "g" }}
acc_z = {{ from = "az", unit = "g" }}
pressure = {{ from = "depth_m", convert = "depth_to_pressure" }}
{FIN_COLUMNS}
fin_freq = "freq_hz"
pose_x = "cam_x"
pose_y = "cam_y"
pose_yaw = "cam_yaw"
"""
"""The mapping of :func:`lab_log` (labels derived from the camera poses)."""


def _quaternion(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(N, 4) x, y, z, w of the ZYX rotation."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.column_stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def specific_force(t: np.ndarray) -> np.ndarray:
    """(N, 3) body-frame specific force of the truth: what a ROS IMU reports."""
    roll, pitch = TRUTH.roll(t), TRUTH.pitch(t)
    a = TRUTH.acc(t) + np.array([0.0, 0.0, G])
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    ax, ay, az = a.T
    return np.column_stack(
        [
            cp * ax - sp * az,
            sp * sr * ax + cr * ay + cp * sr * az,
            sp * cr * ax - sr * ay + cp * cr * az,
        ]
    )


RATES = {"imu": 100.0, "pose": 25.0, "pressure": 20.0, "fins": 10.0}
"""Message rate [Hz] of each topic of :func:`write_bag`."""


@dataclass(frozen=True)
class BagSpec:
    """What :func:`write_bag` and :func:`write_mcap` write."""

    seconds: float = 20.0
    """Length of the log [s]; the topics' rates are :data:`RATES`."""
    custom_fins: bool = False
    """Fin commands as ``lab_msgs/msg/FinCommand`` rather than ``Float64MultiArray``."""
    imu_topic: str = "/imu/data"
    t0: int = 1_700_000_000
    """Header stamp [s since the epoch] of the first message."""
    frd: bool = False
    """An IMU in the forward-right-down frame."""
    orientation: bool = True
    """False: the IMU sends all-zero quaternions."""


Message = tuple[int, str, object, str]
"""(header stamp [ns], topic, message, message type)."""


def bag_messages(ros: int = 2, spec: BagSpec = BagSpec()) -> tuple[Any, list[Message]]:
    """The truth as ROS messages, in time order, with the type store that defines them."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if ros == 1 else Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(FIN_MSG, FIN_TYPE))
    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Quat, Vec = T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Vector3"]
    Point, Pose = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Pose"]
    Imu, PoseStamped = T["sensor_msgs/msg/Imu"], T["geometry_msgs/msg/PoseStamped"]
    Fluid = T["sensor_msgs/msg/FluidPressure"]
    Multi, Layout = T["std_msgs/msg/Float64MultiArray"], T["std_msgs/msg/MultiArrayLayout"]
    Fins = T[FIN_TYPE]

    def header(ns: int) -> object:
        stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        if ros == 1:
            return Header(seq=0, stamp=stamp, frame_id="base_link")
        return Header(stamp=stamp, frame_id="base_link")

    def times(rate: float) -> np.ndarray:
        return np.arange(int(spec.seconds * rate)) / rate

    messages: list[Message] = []
    cov = np.zeros(9)
    t = times(RATES["imu"])
    sign = np.array([1.0, -1.0, -1.0]) if spec.frd else np.ones(3)
    quat = _quaternion(TRUTH.roll(t), sign[1] * TRUTH.pitch(t), sign[2] * TRUTH.yaw(t))
    if not spec.orientation:
        quat = np.zeros_like(quat)
    gyro, force = TRUTH.gyro(t) * sign, specific_force(t) * sign
    for k, tk in enumerate(t):
        ns = spec.t0 * 1_000_000_000 + round(tk * 1e9)
        msg = Imu(
            header=header(ns),
            orientation=Quat(*quat[k]),
            orientation_covariance=cov,
            angular_velocity=Vec(*gyro[k]),
            angular_velocity_covariance=cov,
            linear_acceleration=Vec(*force[k]),
            linear_acceleration_covariance=cov,
        )
        messages.append((ns, spec.imu_topic, msg, Imu.__msgtype__))
    t = times(RATES["pose"])
    pose = TRUTH.pose(t)
    pq = _quaternion(np.zeros(t.size), np.zeros(t.size), pose[:, 2])
    for k, tk in enumerate(t):
        ns = spec.t0 * 1_000_000_000 + round(tk * 1e9)
        msg = PoseStamped(
            header=header(ns),
            pose=Pose(position=Point(pose[k, 0], pose[k, 1], 0.0), orientation=Quat(*pq[k])),
        )
        messages.append((ns, "/camera/pose", msg, PoseStamped.__msgtype__))
    t = times(RATES["pressure"])
    for tk, p in zip(t, pressure(t), strict=True):
        ns = spec.t0 * 1_000_000_000 + round(tk * 1e9)
        messages.append((ns, "/pressure", Fluid(header(ns), float(p), 0.0), Fluid.__msgtype__))
    t = times(RATES["fins"])
    fins = TRUTH.fins(t)
    for tk, row in zip(t, fins, strict=True):
        ns = spec.t0 * 1_000_000_000 + round(tk * 1e9)
        if spec.custom_fins:
            msg = Fins(amplitude=row[0:8:2].copy(), offset=row[1:8:2].copy(), frequency=row[8])
            messages.append((ns, "/fins/cmd", msg, FIN_TYPE))
        else:
            msg = Multi(
                layout=Layout(dim=[], data_offset=0), data=np.r_[np.degrees(row[:8]), row[8]]
            )
            messages.append((ns, "/fins/cmd", msg, Multi.__msgtype__))
    messages.sort(key=lambda m: m[0])
    return store, messages


def write_bag(
    path: Path, ros: int = 2, spec: BagSpec = BagSpec(), *, storage: str = "sqlite3"
) -> Path:
    """Write a ROS 1 (``.bag``) or ROS 2 bag (``sqlite3`` or ``mcap`` storage) with rosbags'
    own writers and type stores; messages are received 1 ms after their header stamp."""
    store, messages = bag_messages(ros, spec)
    serialize = store.serialize_ros1 if ros == 1 else store.serialize_cdr
    if ros == 1:
        from rosbags.rosbag1 import Writer as Writer1

        writer: object = Writer1(path)
    else:
        from rosbags.rosbag2 import StoragePlugin
        from rosbags.rosbag2 import Writer as Writer2

        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        writer = Writer2(path, version=9, storage_plugin=plugin)
    with writer as w:  # type: ignore[attr-defined]
        conns = {}
        for _, topic, _, msgtype in messages:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=store)
        for ns, topic, msg, msgtype in messages:
            w.write(conns[topic], ns + 1_000_000, bytes(serialize(msg, msgtype)))
    return path


def _plain(obj: Any) -> Any:
    """A rosbags message as the dicts and lists ``mcap_ros2`` encodes."""
    if dataclasses.is_dataclass(obj):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, list):
        return [_plain(x) for x in obj]
    return obj


def write_mcap(path: Path, spec: BagSpec = BagSpec()) -> Path:
    """Write the ROS 2 messages of :func:`write_bag` as a bare MCAP file (no metadata.yaml),
    with ``mcap_ros2``'s writer, as Foxglove or a non-ROS logger does."""
    from mcap_ros2.writer import Writer

    store, messages = bag_messages(2, spec)
    with path.open("wb") as handle:
        writer = Writer(handle)
        schemas = {}
        for ns, topic, msg, msgtype in messages:
            if msgtype not in schemas:
                text = store.generate_msgdef(msgtype, ros_version=2)[0]
                schemas[msgtype] = writer.register_msgdef(msgtype, text)
            writer.write_message(topic, schemas[msgtype], _plain(msg), log_time=ns + 1_000_000)
        writer.finish()
    return path


FIN_NAMES = [f"fin{i}_{f}" for i in range(1, 5) for f in ("amp", "offset")] + ["fin_freq"]
FIN_LAYOUT = "[" + ", ".join(f'"{c}"' for c in FIN_NAMES) + "]"

BAG_MAPPING = f"""
robot = "bagbot"
sample_rate = 50.0
split = "train"

[rosbag.imu]
topic = "/imu/data"
frame = "flu"
gravity = "included"

[rosbag.pose]
topic = "/camera/pose"

[rosbag.pressure]
topic = "/pressure"

[rosbag.fins]
topic = "/fins/cmd"
type = "std_msgs/Float64MultiArray"
layout = {FIN_LAYOUT}
unit = "deg"
"""
"""The mapping of :func:`write_bag` with array fin commands (in degrees)."""

FIN_FIELDS = (
    "{ "
    + ", ".join(
        f'fin{i + 1}_amp = "amplitude[{i}]", fin{i + 1}_offset = "offset[{i}]"' for i in range(4)
    )
    + ', fin_freq = "frequency" }'
)

CUSTOM_FINS = f"""
[rosbag.fins]
topic = "/fins/cmd"
type = "lab_msgs/msg/FinCommand"
fields = {FIN_FIELDS}

[rosbag.types]
"lab_msgs/msg/FinCommand" = \"\"\"
float64[] amplitude
float64[] offset
float64 frequency
\"\"\"
"""


def custom_bag_mapping() -> str:
    """:data:`BAG_MAPPING` with the custom fin message instead of the array."""
    head = BAG_MAPPING.split("[rosbag.fins]")[0]
    return head + CUSTOM_FINS
