"""Physical range checks: degrees, deg/s, bar, cm/s, spikes, sidecar robot, simulated data."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dadyn.data.ranges import (
    MAX_BODY_LENGTHS_PER_S,
    SPIKE_Z,
    check_table,
    column_bounds,
    spike_rows,
)
from dadyn.data.recording import Recording
from dadyn.data.validate import validate_recording
from dadyn.errors import Issue
from dadyn.sim import dataset as ds
from dadyn.sim import plan as sim_plan
from dadyn_microcat import MICROCAT_DESCRIPTOR
from dadyn_microcat.hydrodynamics import MICROCAT_HYDRO
from dadyn_ucat import UCAT_DESCRIPTOR
from dadyn_ucat.hydrodynamics import UCAT_HYDRO

from .factory import canonical_recording

SRC = "runs/a.csv"


def _issues(rec: Recording, descriptor: object = UCAT_DESCRIPTOR) -> tuple[list[str], list[str]]:
    warnings: list[Issue] = []
    errors = validate_recording(rec, source=SRC, descriptor=descriptor, warnings=warnings)  # type: ignore[arg-type]
    return [str(e) for e in errors], [str(w) for w in warnings]


def _moving(rec: Recording) -> Recording:
    """The factory recording with a turn of 0.5 rad/s and a swim of 0.3 m/s."""
    t = rec.table["time"].to_numpy()
    rec.table["gyro_z"] = 0.5 * np.sin(t)
    rec.table["vx"] = 0.3 + 0.0 * t
    return rec


def test_factory_and_moving_recordings_pass() -> None:
    assert _issues(_moving(canonical_recording(n_rows=500))) == ([], [])
    rec = canonical_recording(n_rows=500, robot="microcat")
    assert _issues(rec, MICROCAT_DESCRIPTOR) == ([], [])


def test_fin_amplitudes_in_degrees_are_refused() -> None:
    rec = canonical_recording(robot="microcat")
    rec.table["fin1_amp"] = np.degrees(rec.table["fin1_amp"])
    errors, _ = _issues(rec, MICROCAT_DESCRIPTOR)
    assert len(errors) == 1
    peak = rec.table["fin1_amp"].max()
    assert errors[0].startswith(f"{SRC}: column 'fin1_amp', row 0: fin1_amp reaches {peak:.6g}, ")
    assert "amplitude_range [0, 0.96] rad of fin 'front_left' of robot 'microcat'" in errors[0]
    assert "in 50 of 50 rows" in errors[0] and "degrees × π/180" in errors[0]


def test_vertical_fin_offset_beyond_its_range_is_refused() -> None:
    rec = canonical_recording()
    rec.table.loc[7, "fin3_offset"] = 0.2
    errors, _ = _issues(rec)
    fin = UCAT_DESCRIPTOR.fins[2].name
    assert errors == [
        f"{SRC}: column 'fin3_offset', row 7: fin3_offset reaches 0.2, beyond offset_range "
        f"[-0.05, 0.05] rad of fin {fin!r} of robot 'ucat' (± 0.015 tolerance) in 1 of 50 "
        "rows (rows 7); give fin angles in radians (degrees × π/180), or correct the robot's "
        "offset_range"
    ]


def test_gyro_in_degrees_per_second_is_refused() -> None:
    rec = _moving(canonical_recording(n_rows=500))
    rec.table["gyro_z"] = np.degrees(rec.table["gyro_z"])
    errors, _ = _issues(rec)
    bound = 2 * math.pi * 2.3
    beyond = int((rec.table["gyro_z"].abs() > bound).sum())
    assert beyond > 5
    assert len(errors) == 1 and errors[0].startswith(f"{SRC}: column 'gyro_z', row ")
    assert f"in {beyond} of 500 rows" in errors[0] and "deg/s × π/180" in errors[0]


def test_a_few_fast_rows_are_a_warning_with_the_count() -> None:
    rec = _moving(canonical_recording(n_rows=500))
    rec.table.loc[[100, 300], "gyro_z"] = 20.0
    errors, warnings = _issues(rec)
    assert errors == []
    rate = [w for w in warnings if "reaches" in w]
    assert len(rate) == 1 and "in 2 of 500 rows (rows 100, 300)" in rate[0]
    assert "may be real" in rate[0]


def test_pressure_in_bar_is_refused() -> None:
    rec = canonical_recording()
    rec.table["pressure"] = rec.table["pressure"] / 1e5
    errors, _ = _issues(rec, None)
    assert len(errors) == 1 and errors[0].startswith(f"{SRC}: column 'pressure', row 0: ")
    assert "an absolute water pressure, 8e+04 Pa (surface)" in errors[0]
    assert "bar × 1e5" in errors[0]


def test_speed_in_cm_per_s_is_refused() -> None:
    rec = _moving(canonical_recording())
    rec.table["vx"] = 100.0 * rec.table["vx"]
    errors, _ = _issues(rec)
    limit = MAX_BODY_LENGTHS_PER_S * UCAT_DESCRIPTOR.length
    assert len(errors) == 1 and "column 'vx'" in errors[0] and "vx reaches 30," in errors[0]
    assert f"5 body lengths/s of robot 'ucat' ({UCAT_DESCRIPTOR.length:g} m)" in errors[0]
    assert limit == pytest.approx(2.5) and "cm/s × 0.01" in errors[0]


def test_a_huge_single_value_is_an_error_and_a_spike() -> None:
    rec = canonical_recording()
    rec.table.loc[17, "acc_x"] = 1e300
    errors, warnings = _issues(rec)
    assert len(errors) == 1 and errors[0].startswith(f"{SRC}: column 'acc_x', row 17: ")
    assert "acc_x reaches 1e+300" in errors[0] and "in 1 of 50 rows (rows 17)" in errors[0]
    assert len(warnings) == 1 and warnings[0].startswith(f"{SRC}: column 'acc_x', row 17: ")
    assert "single-sample spikes" in warnings[0]


def test_spike_rows_against_a_direct_count() -> None:
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.normal(size=1000))
    x[[10, 500]] += [300.0, -300.0]
    x[700:] += 300.0
    assert spike_rows(x).tolist() == [10, 500]
    x[10] = np.nan
    assert spike_rows(x).tolist() == [500]
    swing = np.r_[np.zeros(50), -0.55, -1.1, -1.7, 0.0, 0.66 * np.linspace(1, 0, 20), np.zeros(9)]
    swing += 0.001 * rng.normal(size=swing.size)
    assert spike_rows(swing).size == 0
    held = np.repeat(np.cumsum(rng.normal(size=100)), 3)
    held[151] += 1000.0
    assert spike_rows(held).tolist() == [151]
    yaw = math.pi - 0.01 + 0.001 * rng.normal(size=400)
    yaw[100] = -math.pi + 0.01
    assert spike_rows(yaw, angle=True).size == 0 and spike_rows(yaw).size > 0
    assert SPIKE_Z == 50.0


def test_bounds_from_the_descriptor() -> None:
    b = column_bounds(MICROCAT_DESCRIPTOR)
    assert b["fin1_amp"].lo == pytest.approx(-0.05 * 0.96 - 0.01)
    assert b["fin1_amp"].hi == pytest.approx(0.96 * 1.05 + 0.01)
    assert b["gyro_x"].hi == pytest.approx(2 * math.pi * 3.0)
    assert b["vx"].hi == pytest.approx(5 * 0.15)
    assert b["acc_x"].hi == pytest.approx(2 * math.pi * 3.0 * 5 * 0.15)
    gravity = column_bounds(MICROCAT_DESCRIPTOR, gravity=True)
    assert gravity["acc_z"].hi == pytest.approx(b["acc_z"].hi + 9.80665)
    assert b["pressure"].hi == pytest.approx(0.8e5 + 1025 * 9.80665 * 200)
    assert "gyro_x" not in column_bounds(None)


def test_a_sidecar_for_another_robot_is_refused_naming_both() -> None:
    rec = canonical_recording(robot="ucat")
    errors = validate_recording(
        rec,
        source=SRC,
        descriptor=MICROCAT_DESCRIPTOR,
        sidecar="runs/a.json",
        robot_source="labs/m/robot.toml",
    )
    assert [str(e) for e in errors] == [
        "runs/a.json: field 'robot' is 'ucat', but the recording is read as robot 'microcat' "
        "(labs/m/robot.toml); fix the sidecar's robot or move the recording to its robot's "
        "folder"
    ]


@pytest.mark.parametrize(
    ("descriptor", "hydro"),
    [(UCAT_DESCRIPTOR, UCAT_HYDRO), (MICROCAT_DESCRIPTOR, MICROCAT_HYDRO)],
    ids=["ucat", "microcat"],
)
def test_simulated_recordings_pass_with_no_warning(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, descriptor: object, hydro: object
) -> None:
    monkeypatch.setattr(sim_plan, "DEFAULT_SPLITS", sim_plan.SplitMinutes(val=0.1, test=0.1))
    recs = ds.default_dataset(descriptor, hydro, seed=0, minutes=0.2, cache_dir=tmp_path)  # type: ignore[arg-type]
    assert len(recs) >= 3
    for rec in recs:
        found = check_table(rec.table, source=rec.recording_id, descriptor=descriptor)  # type: ignore[arg-type]
        assert (found.errors, found.warnings) == ([], [])
        assert isinstance(rec.table, pd.DataFrame)


def _turning(n_rows: int = 1000) -> Recording:
    """A recording that turns at up to 0.2 rad/s, with the yaw that gyro_z integrates to."""
    rec = canonical_recording(n_rows=n_rows, robot="labbot")
    t = rec.table["time"].to_numpy() - rec.table["time"].iloc[0]
    rec.table["gyro_z"] = 0.2 * np.sin(0.5 * t)
    rec.table["yaw"] = 0.4 * (1.0 - np.cos(0.5 * t))
    rec.table["fin_freq"] = 2.0
    return rec


def test_without_a_descriptor_a_slow_gyro_in_deg_per_s_is_told_by_the_yaw() -> None:
    """Below any bound (11.5 deg/s), a gyro in deg/s still integrates 57× faster than yaw."""
    assert _issues(_turning(), None) == ([], [])
    rec = _turning()
    rec.table["gyro_z"] = np.degrees(rec.table["gyro_z"])
    ratio = f"{180 / math.pi:.3g}"
    assert _issues(rec, None) == (
        [
            f"{SRC}: column 'gyro_z': gyro_z integrates {ratio}× faster than yaw turns: gyro_z "
            "looks like degrees per second; give angular rates in rad/s (deg/s × π/180)"
        ],
        [],
    )
    rec = _turning()
    rec.table["yaw"] = np.degrees(rec.table["yaw"])
    errors, _ = _issues(rec, None)
    assert errors == [
        f"{SRC}: column 'yaw': yaw turns {ratio}× faster than gyro_z integrates: yaw looks "
        "like degrees; give angles in radians (degrees × π/180)"
    ]


def test_without_a_descriptor_rates_are_bounded_by_the_recordings_fin_frequency() -> None:
    rec = _moving(canonical_recording(n_rows=500))
    rec.table["fin_freq"] = 1.5
    rec.table["gyro_z"] = np.degrees(rec.table["gyro_z"])
    beyond = int((rec.table["gyro_z"].abs() > 3 * math.pi).sum())
    errors, _ = _issues(rec, None)
    assert len(errors) == 1
    assert errors[0].startswith(f"{SRC}: column 'gyro_z', row ")
    assert (
        f"beyond 2π × 1.5 Hz, one turn per stroke at the recording's highest fin frequency in "
        f"{beyond} of 500 rows" in errors[0]
    )


def test_without_a_descriptor_fin_frequencies_stay_below_20_hz() -> None:
    """Found by tests/data/test_fuzz.py: a fin frequency of 9e15 Hz passed without a robot."""
    rec = canonical_recording(n_fins=5)
    rec.table.loc[20, "fin_freq"] = 2.0**53
    errors, _ = _issues(rec, None)
    assert errors == [
        f"{SRC}: column 'fin_freq', row 20: fin_freq reaches 9.0072e+15, beyond 0 to 20 Hz (no "
        "fin strokes faster) in 1 of 50 rows (rows 20); give fin frequencies in Hz (rad/s ÷ "
        "2π), or describe the robot to check its own range"
    ]


@pytest.mark.parametrize(
    ("pressure", "guess"),
    [
        (0.5, "a depth in metres, or a gauge pressure in bar"),
        (1.1, "bar or psi (absolute), or a depth in metres"),
        (35.0, "a depth in metres"),
        (110.0, "kPa (absolute)"),
        (1100.0, "kPa, or hPa or mbar (absolute)"),
        (2.0e4, "hPa or mbar (absolute)"),
        (3.0e4, "a gauge pressure in Pa (without the atmosphere's)"),
    ],
)
def test_without_a_descriptor_pressure_says_what_unit_it_looks_like(
    pressure: float, guess: str
) -> None:
    rec = canonical_recording(robot="labbot")
    rec.table["pressure"] = pressure * (1.0 + 1e-3 * np.sin(rec.table["time"]))
    errors, _ = _issues(rec, None)
    assert len(errors) == 1 and errors[0].startswith(f"{SRC}: column 'pressure', row 0: ")
    assert f"; it looks like {guess}; give absolute pressure in Pa (bar × 1e5," in errors[0]


def test_time_in_milliseconds_is_refused_by_its_sample_rate() -> None:
    rec = canonical_recording(robot="labbot")
    rec.table["time"] = 1000.0 * rec.table["time"]
    rec = Recording(rec.meta.model_copy(update={"sample_rate": 0.05}), rec.table)
    assert _issues(rec, None) == (
        [
            f"{SRC}: column 'time': time: the median step 20 s (0.05 Hz) is outside the 1 to "
            "10000 Hz that robots record at; it looks like milliseconds; give time in seconds"
        ],
        [],
    )


def test_gaps_in_time_are_a_warning() -> None:
    rec = canonical_recording(robot="labbot")
    time = rec.table["time"].to_numpy().copy()
    time[30:] += 2.0
    rec.table["time"] = time
    assert _issues(rec, None) == (
        [],
        [
            f"{SRC}: column 'time', row 30: time: gaps over 5 time steps (the longest 2.02 s) "
            "before 1 of 50 rows (rows 30); the recording may join several runs: split it at "
            "the gaps"
        ],
    )


@pytest.mark.parametrize("prefix", ["true_", "clean_"])
def test_diagnostic_speeds_and_rates_get_the_label_checks_and_messages(prefix: str) -> None:
    """A ``true_*`` or ``clean_*`` column in cm/s or deg/s is refused with the message its
    label column gets, the column's name swapped."""
    messages = {}
    for name in ("vx", f"{prefix}vx", "wz", f"{prefix}wz"):
        rec = _moving(canonical_recording(n_rows=500))
        if name.endswith("vx"):
            rec.table[name] = 100.0 * rec.table["vx"]
        else:
            rec.table[name] = np.degrees(rec.table["gyro_z"])
        messages[name], _ = _issues(rec)
    for base in ("vx", "wz"):
        (label,) = messages[base]
        assert messages[f"{prefix}{base}"] == [label.replace(base, f"{prefix}{base}")]
    assert "cm/s × 0.01" in messages[f"{prefix}vx"][0]
    assert "deg/s × π/180" in messages[f"{prefix}wz"][0]
