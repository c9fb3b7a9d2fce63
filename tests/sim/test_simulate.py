"""One simulated recording: canonical, seeded, with provenance and a bounded depth."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from dadyn.data.recording import Recording
from dadyn.data.validate import validate_recording
from dadyn.robot import G0, RobotDescriptor
from dadyn.sim.params import DEFAULT_SENSOR_MODEL, HydroParams
from dadyn.sim.scenarios import make_program
from dadyn.sim.simulate import canonical_columns, simulate_motion, simulate_recording
from dadyn.sim.version import SIM_VERSION


def _record(
    descriptor: RobotDescriptor, hydro: HydroParams, seed: int, seconds: float = 60.0
) -> Recording:
    program = make_program("mixed", descriptor, duration=seconds, seed=seed)
    return simulate_recording(
        descriptor, hydro, program, seed=seed, recording_id="train-000", split="train"
    )


def test_recording_is_canonical(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    descriptor, hydro = robot
    rec = _record(descriptor, hydro, 0)
    assert validate_recording(rec, source="sim", descriptor=descriptor) == []
    table = rec.table
    assert list(table.columns) == canonical_columns(descriptor.n_fins)
    assert len(table) == 60 * 50 + 1
    assert np.allclose(np.diff(table["time"]), 1.0 / descriptor.sample_rate)
    assert table["yaw"].between(-np.pi, np.pi).all()
    assert table["fin_freq"].between(*descriptor.fins[0].frequency_range).all()
    frames = table["pose_x"].notna()
    assert frames.equals(table["pose_yaw"].notna())
    assert 0.4 < frames.mean() < 0.6
    assert table[["true_vx", "true_vy", "true_wz"]].notna().all().all()


def test_metadata_carries_the_provenance(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    descriptor, hydro = robot
    rec = _record(descriptor, hydro, 3, seconds=10.0)
    meta = rec.meta
    assert (meta.robot, meta.recording_id, meta.split) == (descriptor.name, "train-000", "train")
    assert meta.sample_rate == descriptor.sample_rate
    prov = meta.provenance
    assert prov["simulator"] == "dadyn.sim" and prov["sim_version"] == SIM_VERSION
    assert prov["seed"] == 3 and prov["scenario"] == "mixed"
    assert len(prov["config_hash"]) == 16


def test_same_seed_same_recording(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    descriptor, hydro = robot
    a, b, c = (_record(descriptor, hydro, s, seconds=20.0) for s in (1, 1, 2))
    pd.testing.assert_frame_equal(a.table, b.table)
    assert not a.table["gyro_z"].equals(c.table["gyro_z"])


def test_depth_hold_keeps_the_depth_bounded(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    """Ten minutes of mixed manoeuvres stay within ±0.5 m of the 1 m reference depth; the
    recorded offsets are what the depth hold sent (different from the open-loop program)."""
    descriptor, hydro = robot
    program = make_program("mixed", descriptor, duration=600.0, seed=9)
    commands = program.commands(descriptor.sample_rate, descriptor.n_fins)
    sim = simulate_motion(descriptor, hydro, commands)
    depth = -sim.motion.pos[:, 2]
    assert depth.min() > 0.5 and depth.max() < 1.5
    assert not np.allclose(sim.commands.offset, commands.offset)
    lateral = [i for i, f in enumerate(descriptor.fins) if f.role == "lateral"]
    vertical = [i for i, f in enumerate(descriptor.fins) if f.role == "vertical"]
    assert np.allclose(sim.commands.offset[:, vertical], commands.offset[:, vertical])
    assert np.abs(sim.commands.offset[:, lateral] - commands.offset[:, lateral]).max() <= 0.3 + 1e-9


def test_pressure_tracks_depth(robot: tuple[RobotDescriptor, HydroParams]) -> None:
    descriptor, hydro = robot
    rec = _record(descriptor, hydro, 4, seconds=120.0)
    depth = (rec.table["pressure"] - DEFAULT_SENSOR_MODEL.p_atm) / (hydro.rho * G0)
    assert depth.between(0.4, 1.6).all()


@pytest.mark.parametrize("column", ["gyro_x", "gyro_y", "gyro_z", "acc_x", "acc_y", "acc_z"])
def test_imu_sees_the_fin_frequency(
    robot: tuple[RobotDescriptor, HydroParams], column: str
) -> None:
    """A steady gait shakes the body: each IMU channel's spectrum peaks at f, 2f or 3f."""
    from dadyn.sim.scenarios import steady_program

    descriptor, hydro = robot
    f = 1.5
    a = 0.8 * descriptor.fins[0].amplitude_range[1]
    program = steady_program(descriptor, duration=60.0, amp=a, freq=f)
    rec = simulate_recording(descriptor, hydro, program, seed=0, recording_id="s", split=None)
    x = rec.table[column].to_numpy()[1000:]
    spectrum = np.abs(np.fft.rfft(x - x.mean()))
    freqs = np.fft.rfftfreq(x.size, 1.0 / descriptor.sample_rate)
    peak = freqs[np.argmax(spectrum)]
    assert min(abs(peak - k * f) for k in (1, 2, 3)) < 0.05
