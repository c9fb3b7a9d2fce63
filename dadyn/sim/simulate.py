"""Simulate one recording: program → 6-DOF motion (numba RK4) → sensors → canonical table.

Rates: commands and the canonical rows at ``descriptor.sample_rate``; RK4 at
:attr:`SimSettings.rate` or above (a multiple of both rates); the true motion is kept at the IMU
rate, the IMU is simulated there and brought to the grid by a zero-phase FIR anti-alias filter
and decimation; pressure is sampled at its own rate and held; camera frames land on sample rows.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pandas as pd

from dadyn.data.recording import Recording, RecordingMeta, Split
from dadyn.data.schema import (
    DIAGNOSTIC_COLUMNS,
    LABEL_COLUMNS,
    POSE_COLUMNS,
    SENSOR_COLUMNS,
    fin_columns,
)
from dadyn.robot import G0, RobotDescriptor
from dadyn.sim.body import BodyModel, body_model
from dadyn.sim.integrate import N_RIGID, KernelModel, kernel_model, simulate_kernel, step_counts
from dadyn.sim.labels import clean_labels, recording_labels
from dadyn.sim.params import (
    DEFAULT_SENSOR_MODEL,
    DEFAULT_SETTINGS,
    HydroParams,
    SensorModel,
    SimSettings,
)
from dadyn.sim.scenarios import Commands, Program
from dadyn.sim.sensors import (
    Motion,
    simulate_camera,
    simulate_imu,
    simulate_pressure,
    to_grid,
    wrap,
)
from dadyn.sim.version import SIM_VERSION

SENSOR_STREAMS = ("initial", "imu", "pressure", "camera")
"""Independent random streams of one recording, spawned from its seed in this order."""


def config_hash(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    settings: SimSettings = DEFAULT_SETTINGS,
    sensor_model: SensorModel = DEFAULT_SENSOR_MODEL,
) -> str:
    """A short hash of everything but the seed and program that decides a simulated recording."""
    return short_hash(
        {
            "sim_version": SIM_VERSION,
            "descriptor": descriptor.model_dump(mode="json"),
            "hydro": hydro.model_dump(mode="json"),
            "settings": settings.model_dump(mode="json"),
            "sensor_model": sensor_model.model_dump(mode="json"),
        }
    )


def short_hash(payload: object) -> str:
    """16 hex digits of the SHA-256 of ``payload`` as key-sorted JSON (cache and config keys)."""
    blob = json.dumps(payload, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


@lru_cache(maxsize=16)
def vehicle(
    descriptor: RobotDescriptor, hydro: HydroParams, blade_elements: int
) -> tuple[BodyModel, KernelModel]:
    """The body model of a robot and its packed kernel arrays (cached per robot)."""
    body = body_model(descriptor, hydro, blade_elements)
    return body, kernel_model(body, hydro)


@dataclass(frozen=True)
class Simulation:
    """The outcome of integrating a program: true motion and the commands the fins received."""

    motion: Motion
    commands: Commands
    body: BodyModel


def initial_state(
    body: BodyModel, commands: Commands, *, depth: float, yaw: float = 0.0
) -> np.ndarray:
    """At rest at ``depth``, level, heading ``yaw``, servos at their first commanded angle."""
    x0 = np.zeros(N_RIGID + body.fins.n)
    x0[2] = -depth
    x0[3], x0[6] = math.cos(yaw / 2.0), math.sin(yaw / 2.0)
    x0[N_RIGID:] = commands.offset[0] + commands.amp[0] * math.sin(commands.phase[0])
    return x0


def simulate_motion(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    commands: Commands,
    *,
    settings: SimSettings = DEFAULT_SETTINGS,
    x0: np.ndarray | None = None,
    yaw: float = 0.0,
) -> Simulation:
    """Integrate ``commands`` (on the sample grid) from ``x0`` (default: :func:`initial_state`).

    Returns the true motion at the IMU rate and the commands with the offsets the depth hold
    actually sent.
    """
    body, km = vehicle(descriptor, hydro, settings.blade_elements)
    n_sub, out_every = step_counts(settings, descriptor.sample_rate, descriptor.sensors.imu.rate)
    if n_sub % out_every:
        raise ValueError("the IMU rate must be a multiple of the sample rate")
    if x0 is None:
        x0 = initial_state(body, commands, depth=settings.depth_ref, yaw=yaw)
    fins = body.fins
    ctrl = np.array(
        [settings.depth_kp, settings.depth_kd, settings.depth_max_correction, settings.depth_ref]
    )
    states, nudot, off = simulate_kernel(
        np.asarray(x0, dtype=np.float64),
        np.ascontiguousarray(commands.amp, dtype=np.float64),
        np.ascontiguousarray(commands.offset, dtype=np.float64),
        np.ascontiguousarray(commands.freq, dtype=np.float64),
        commands.phase,
        n_sub,
        out_every,
        1.0 / descriptor.sample_rate,
        tuple(km),
        fins.length,
        fins.lateral.astype(np.float64),
        fins.offset_lo,
        fins.offset_hi,
        ctrl,
    )
    per = n_sub // out_every
    time = np.arange(states.shape[0]) / (descriptor.sample_rate * per)
    motion = Motion(
        time=time,
        pos=states[:, :3],
        quat=states[:, 3:7],
        nu=states[:, 7:13],
        nudot=nudot,
        theta=states[:, N_RIGID:],
    )
    applied = Commands(time=commands.time, amp=commands.amp, offset=off, freq=commands.freq)
    return Simulation(motion=motion, commands=applied, body=body)


def canonical_columns(n_fins: int) -> list[str]:
    """The columns of a simulated recording, in order."""
    return [
        *SENSOR_COLUMNS,
        *fin_columns(n_fins),
        *LABEL_COLUMNS,
        *POSE_COLUMNS,
        *DIAGNOSTIC_COLUMNS,
    ]


def streams(seed: int) -> dict[str, np.random.Generator]:
    """The independent generators of one recording (:data:`SENSOR_STREAMS`) from its seed."""
    children = np.random.SeedSequence(seed).spawn(len(SENSOR_STREAMS))
    return {k: np.random.default_rng(c) for k, c in zip(SENSOR_STREAMS, children, strict=True)}


def sensor_table(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    sim: Simulation,
    seed: int,
    *,
    settings: SimSettings = DEFAULT_SETTINGS,
    sensor_model: SensorModel = DEFAULT_SENSOR_MODEL,
) -> pd.DataFrame:
    """The canonical table of a simulation, with sensor errors drawn from ``seed``'s streams.

    Labels by the configured pipeline (:attr:`SimSettings.labels`); diagnostics: the true
    planar velocity (``true_*``) and the clean labels (``clean_*``, :mod:`dadyn.sim.labels`).
    """
    rngs = streams(seed)
    rng_imu, rng_p, rng_cam = rngs["imu"], rngs["pressure"], rngs["camera"]
    motion, cmd = sim.motion, sim.commands
    sensors = descriptor.sensors
    factor = round(motion.rate / descriptor.sample_rate)
    grid = cmd.time
    n = grid.size

    imu = simulate_imu(motion, sensors.imu, sensor_model, rng_imu)
    gyro = to_grid(imu.gyro, factor)[:n]
    acc = to_grid(imu.acc_heading(G0), factor)[:n]
    pressure = simulate_pressure(motion, grid, sensors.pressure, hydro, sensor_model, rng_p)
    pose = simulate_camera(motion, grid, sensors.camera, sensor_model, rng_cam)
    vx, vy, wz = (a[::factor][:n] for a in motion.planar_velocity())

    data: dict[str, np.ndarray] = {
        "time": grid,
        "pressure": pressure,
        "roll": imu.roll[::factor][:n],
        "pitch": imu.pitch[::factor][:n],
        "yaw": imu.yaw[::factor][:n],
        "gyro_x": gyro[:, 0],
        "gyro_y": gyro[:, 1],
        "gyro_z": gyro[:, 2],
        "acc_x": acc[:, 0],
        "acc_y": acc[:, 1],
        "acc_z": acc[:, 2],
    }
    for i in range(descriptor.n_fins):
        data[f"fin{i + 1}_amp"] = cmd.amp[:, i]
        data[f"fin{i + 1}_offset"] = wrap(cmd.offset[:, i])
    data["fin_freq"] = cmd.freq
    data["pose_x"], data["pose_y"], data["pose_yaw"] = pose[:, 0], pose[:, 1], pose[:, 2]
    labels = recording_labels(pd.DataFrame(data), settings)
    clean = clean_labels(descriptor, sim, settings)
    for c in LABEL_COLUMNS:
        data[c] = labels[c].to_numpy()
    data["true_vx"], data["true_vy"], data["true_wz"] = vx, vy, wz
    for c in LABEL_COLUMNS:
        data[f"clean_{c}"] = clean[c].to_numpy()
    return pd.DataFrame(data, columns=canonical_columns(descriptor.n_fins))


def simulate_recording(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    program: Program,
    *,
    seed: int,
    recording_id: str,
    split: Split | None,
    settings: SimSettings = DEFAULT_SETTINGS,
    sensor_model: SensorModel = DEFAULT_SENSOR_MODEL,
) -> Recording:
    """Simulate one canonical recording of ``program`` on a robot.

    Parameters
    ----------
    descriptor, hydro
        The robot and its hydrodynamic parameters.
    program
        The command program (see :mod:`dadyn.sim.scenarios`).
    seed
        Seed of the sensor errors and the initial heading (the program has its own).
    recording_id, split
        Written into the metadata.
    settings, sensor_model
        Simulator settings (integration rate, depth hold) and error-process shapes.

    Returns
    -------
    Recording
        The canonical table at ``descriptor.sample_rate`` and its metadata (provenance: simulator,
        version, seed, scenario, program seed, config hash).
    """
    commands = program.commands(descriptor.sample_rate, descriptor.n_fins)
    yaw0 = float(streams(seed)["initial"].uniform(-math.pi, math.pi))
    sim = simulate_motion(descriptor, hydro, commands, settings=settings, yaw=yaw0)
    table = sensor_table(descriptor, hydro, sim, seed, settings=settings, sensor_model=sensor_model)
    meta = RecordingMeta(
        robot=descriptor.name,
        recording_id=recording_id,
        sample_rate=descriptor.sample_rate,
        split=split,
        provenance={
            "simulator": "dadyn.sim",
            "sim_version": SIM_VERSION,
            "seed": seed,
            "scenario": program.name,
            "program_seed": program.seed,
            "duration": program.duration,
            "labels": settings.labels,
            "config_hash": config_hash(descriptor, hydro, settings, sensor_model),
        },
    )
    return Recording(meta=meta, table=table)
