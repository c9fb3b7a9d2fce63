"""Regenerate the sample data of ``docs/examples`` from the simulator, deterministically.

``python docs/examples/make_samples.py`` (from the repository root) simulates the SeaBee of
the example plugin (``dadyn_example_robot``: its descriptor, with Micro-CAT's hydrodynamics
scaled to its length and mass) on short seeded programs and writes what the docs' examples
read (``docs/importing.md``, ``docs/plugins.md``):

- ``labs/seabee/``: a data-folder robot, ``robot.toml`` and canonical recordings (train 30 s,
  val 10 s, test 10 s; sensors, fin commands, labels and camera poses stored as float32);
- ``logs/run1.csv`` and ``logs/run2.parquet``: lab logs (milliseconds, degrees, deg/s, a
  z-down gyro axis, body-frame specific force in g, depth in metres, camera frames as empty
  cells between them) that ``maps/lab.toml`` maps;
- ``bags/run3/``: a ROS 2 bag folder (MCAP storage) and ``logs/run4.mcap``, a bare MCAP file,
  both with an IMU (gravity included, orientation), camera poses, pressure, fin commands as a
  ``Float64MultiArray`` in degrees and a DVL twist (the simulator's true velocity, mapped as
  the second truth ``true_*``), which ``maps/ros.toml`` maps.

The same seeds give the same tables and messages on every run; the mappings are written by
hand and not touched.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from dadyn.atomic import atomic_path
from dadyn.data.recording import Recording
from dadyn.data.validate import validate_recording
from dadyn.folder_robot import descriptor_to_toml
from dadyn.registry import registry
from dadyn.robot import G0, RobotDescriptor
from dadyn.sim.params import HydroParams
from dadyn.sim.scaling import scaled_hydro
from dadyn.sim.scenarios import make_program
from dadyn.sim.simulate import simulate_recording

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "dadyn_example_robot" / "src"))
from dadyn_example_robot import SEABEE  # noqa: E402

ROBOT_RECORDINGS = (("train-000", "train", 30.0, 1), ("val-000", "val", 10.0, 2))
ROBOT_RECORDINGS += (("test-000", "test", 10.0, 3),)
"""(recording id, split, seconds, seed) of the data-folder robot's recordings."""
LOG_SECONDS, LOG_SEED = 10.0, 4
"""Length and seed of each lab log and bag (each log its own program: seed + index)."""
WATER_DENSITY = 1025.0
"""[kg/m³] of the depth in the lab logs: ``maps/lab.toml``'s ``water_density``."""
ATMOSPHERE = 101_325.0
T0_MS = 81_234_560
"""The lab clock [ms] at the first row of a lab log."""
T0_NS = 1_750_000_000 * 10**9
"""The header stamp [ns since the epoch] of a bag's first message."""
DIAGNOSTICS = ("true_", "clean_")


def seabee_hydro() -> HydroParams:
    """Micro-CAT's hydrodynamics scaled to SeaBee's length, its inertia to SeaBee's mass."""
    microcat = registry("robots").create("microcat")
    s = SEABEE.length / microcat.descriptor().length
    hydro = scaled_hydro(microcat.hydrodynamics(), s)
    mass_factor = SEABEE.mass / (microcat.descriptor().mass * s**3)
    return hydro.model_copy(update={"inertia": tuple(i * mass_factor for i in hydro.inertia)})


def simulate(recording_id: str, split: str | None, seconds: float, seed: int) -> Recording:
    """One SeaBee recording of the mixed program of ``seed``."""
    program = make_program("mixed", SEABEE, duration=seconds, seed=seed)
    return simulate_recording(
        SEABEE, seabee_hydro(), program, seed=seed, recording_id=recording_id, split=split
    )


def write_parquet(table: pd.DataFrame, path: Path) -> None:
    """A table as zstd-compressed Parquet, written atomically."""
    with atomic_path(path, force=True) as tmp:
        pq.write_table(
            pa.Table.from_pandas(table, preserve_index=False),
            tmp,
            compression="zstd",
            compression_level=19,
        )


def write_robot_folder(folder: Path, descriptor: RobotDescriptor) -> None:
    """``robot.toml`` and the canonical recordings of a data-folder robot."""
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(folder / "robot.toml", force=True) as tmp:
        tmp.write_text(descriptor_to_toml(descriptor), encoding="utf-8")
    for recording_id, split, seconds, seed in ROBOT_RECORDINGS:
        rec = simulate(recording_id, split, seconds, seed)
        table = rec.table[[c for c in rec.table.columns if not c.startswith(DIAGNOSTICS)]]
        table = table.astype({c: np.float32 for c in table.columns if c != "time"})
        rec = Recording(meta=rec.meta, table=table)
        path = folder / f"{recording_id}.parquet"
        problems = validate_recording(rec, source=str(path))
        if problems:
            raise SystemExit("\n".join(str(p) for p in problems))
        write_parquet(table, path)
        with atomic_path(path.with_suffix(".json"), force=True) as tmp:
            tmp.write_text(rec.meta.model_dump_json(indent=2) + "\n", encoding="utf-8")


def specific_force(table: pd.DataFrame) -> np.ndarray:
    """(N, 3) body-frame specific force [m/s²]: the canonical heading-frame acceleration with
    gravity added, rotated into the body by roll and pitch (what an IMU measures)."""
    roll, pitch = table["roll"].to_numpy(), table["pitch"].to_numpy()
    ax, ay, az = (table[f"acc_{a}"].to_numpy() for a in "xyz")
    az = az + G0
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    return np.column_stack(
        [
            cp * ax - sp * az,
            sp * sr * ax + cr * ay + cp * sr * az,
            sp * cr * ax - sr * ay + cp * cr * az,
        ]
    )


def lab_log(table: pd.DataFrame) -> pd.DataFrame:
    """A canonical table as a lab logs it, rounded as a logger prints it."""
    force = specific_force(table) / G0
    log = {"t_ms": T0_MS + np.round(1000.0 * table["time"].to_numpy()).astype(np.int64)}
    for name in ("roll", "pitch", "yaw"):
        log[f"{name}_deg"] = np.degrees(table[name]).round(3)
    for a, sign in zip("xyz", (1.0, 1.0, -1.0), strict=True):
        log[f"g{a}"] = (sign * np.degrees(table[f"gyro_{a}"])).round(3)
    for j, a in enumerate("xyz"):
        log[f"a{a}"] = force[:, j].round(5)
    log["depth_m"] = ((table["pressure"] - ATMOSPHERE) / (WATER_DENSITY * G0)).round(4)
    for i in range(1, SEABEE.n_fins + 1):
        log[f"s{i}_amp"] = np.degrees(table[f"fin{i}_amp"]).round(2)
        log[f"s{i}_off"] = np.degrees(table[f"fin{i}_offset"]).round(2)
    log["freq_hz"] = table["fin_freq"].round(3)
    for src, dst in (("pose_x", "cam_x"), ("pose_y", "cam_y"), ("pose_yaw", "cam_yaw")):
        log[dst] = table[src].round(4)
    return pd.DataFrame(log)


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


def bag_messages(table: pd.DataFrame) -> tuple[object, list[tuple[int, str, object, str]]]:
    """A canonical table as ROS 2 messages (stamp [ns], topic, message, type), in time order:
    IMU, pressure and camera at their rows, fin commands at 10 Hz, the DVL at 5 Hz."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Quat, Vec = T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Vector3"]
    Point, Pose = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Pose"]
    Imu, PoseStamped = T["sensor_msgs/msg/Imu"], T["geometry_msgs/msg/PoseStamped"]
    Fluid, Twist = T["sensor_msgs/msg/FluidPressure"], T["geometry_msgs/msg/Twist"]
    TwistStamped = T["geometry_msgs/msg/TwistStamped"]
    Multi, Layout = T["std_msgs/msg/Float64MultiArray"], T["std_msgs/msg/MultiArrayLayout"]
    stamps = T0_NS + np.round(table["time"].to_numpy() * 1e9).astype(np.int64)

    def header(ns: int) -> object:
        return Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="base_link")

    cov = np.zeros(9)
    quat = _quaternion(*(table[c].to_numpy() for c in ("roll", "pitch", "yaw")))
    gyro = table[["gyro_x", "gyro_y", "gyro_z"]].to_numpy()
    force = specific_force(table)
    pose = table[["pose_x", "pose_y", "pose_yaw"]].to_numpy()
    pose_q = _quaternion(np.zeros(len(table)), np.zeros(len(table)), pose[:, 2])
    fins = table[[*(f"fin{i}_{f}" for i in range(1, 5) for f in ("amp", "offset"))]].to_numpy()
    truth = table[["true_vx", "true_vy", "true_wz"]].to_numpy()
    out: list[tuple[int, str, object, str]] = []
    for k, ns in enumerate(int(s) for s in stamps):
        imu = Imu(
            header=header(ns),
            orientation=Quat(*quat[k]),
            orientation_covariance=cov,
            angular_velocity=Vec(*gyro[k]),
            angular_velocity_covariance=cov,
            linear_acceleration=Vec(*force[k]),
            linear_acceleration_covariance=cov,
        )
        out.append((ns, "/imu/data", imu, Imu.__msgtype__))
        if np.isfinite(pose[k, 0]):
            where = Pose(position=Point(pose[k, 0], pose[k, 1], 0.0), orientation=Quat(*pose_q[k]))
            out.append(
                (ns, "/camera/pose", PoseStamped(header(ns), where), PoseStamped.__msgtype__)
            )
        msg = Fluid(header(ns), float(table["pressure"].iloc[k]), 0.0)
        out.append((ns, "/pressure", msg, Fluid.__msgtype__))
        if k % 5 == 0:
            data = np.r_[np.degrees(fins[k]), table["fin_freq"].iloc[k]]
            msg = Multi(layout=Layout(dim=[], data_offset=0), data=data)
            out.append((ns, "/fins/cmd", msg, Multi.__msgtype__))
        if k % 10 == 0:
            twist = Twist(
                linear=Vec(truth[k, 0], truth[k, 1], 0.0), angular=Vec(0.0, 0.0, truth[k, 2])
            )
            out.append(
                (ns, "/dvl/twist", TwistStamped(header(ns), twist), TwistStamped.__msgtype__)
            )
    out.sort(key=lambda m: m[0])
    return store, out


def write_bag(table: pd.DataFrame, folder: Path) -> None:
    """A ROS 2 bag folder (MCAP storage, the file zstd-compressed) with rosbags' writer; each
    message is received 1 ms after its header stamp. The bag is written in a scratch folder
    and moved into place whole."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.writer import CompressionFormat, CompressionMode

    store, messages = bag_messages(table)
    folder.parent.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=f".{folder.name}-", dir=folder.parent))
    try:
        bag = Writer(scratch / folder.name, version=9, storage_plugin=StoragePlugin.MCAP)
        bag.set_compression(CompressionMode.FILE, CompressionFormat.ZSTD)
        with bag as writer:
            conns: dict[str, object] = {}
            for ns, topic, msg, msgtype in messages:
                if topic not in conns:
                    conns[topic] = writer.add_connection(topic, msgtype, typestore=store)
                data = bytes(store.serialize_cdr(msg, msgtype))
                writer.write(conns[topic], ns + 10**6, data)
        if folder.exists():
            shutil.rmtree(folder)
        (scratch / folder.name).rename(folder)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _plain(obj: object) -> object:
    """A rosbags message as the dicts and lists ``mcap_ros2`` encodes."""
    import dataclasses

    if dataclasses.is_dataclass(obj):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, list):
        return [_plain(x) for x in obj]
    return obj


def write_mcap(table: pd.DataFrame, path: Path) -> None:
    """The same messages as a bare MCAP file (no ``metadata.yaml``), with ``mcap_ros2``'s
    writer, as Foxglove or a non-ROS logger writes one."""
    from mcap_ros2.writer import Writer

    store, messages = bag_messages(table)
    with atomic_path(path, force=True) as tmp, tmp.open("wb") as handle:
        writer = Writer(handle)
        schemas: dict[str, object] = {}
        for ns, topic, msg, msgtype in messages:
            if msgtype not in schemas:
                text = store.generate_msgdef(msgtype, ros_version=2)[0]
                schemas[msgtype] = writer.register_msgdef(msgtype, text)
            writer.write_message(topic, schemas[msgtype], _plain(msg), log_time=ns + 10**6)
        writer.finish()


def main(argv: list[str] | None = None) -> None:
    """Write every sample file under ``--out`` (default: this script's folder)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE, help="folder to write into")
    out = parser.parse_args(argv).out
    write_robot_folder(out / "labs" / "seabee", SEABEE)
    logs = [simulate(f"log-{i}", None, LOG_SECONDS, LOG_SEED + i).table for i in range(4)]
    (out / "logs").mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "logs" / "run1.csv", force=True) as tmp:
        lab_log(logs[0]).to_csv(tmp, index=False)
    write_parquet(lab_log(logs[1]), out / "logs" / "run2.parquet")
    write_bag(logs[2], out / "bags" / "run3")
    write_mcap(logs[3], out / "logs" / "run4.mcap")


if __name__ == "__main__":
    main()
