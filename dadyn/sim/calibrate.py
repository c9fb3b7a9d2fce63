"""The figures of docs/simulator.md: speeds, label errors, sensor noise and the domain gap.

Run ``python -m dadyn.sim.calibrate ucat microcat`` to print every table of the document for two
simulated robot plugins, found through the robot registry (it simulates a few minutes per robot).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy.optimize import brentq
from scipy.signal import welch

from dadyn.data.recording import Recording
from dadyn.robot import G0, RobotDescriptor
from dadyn.sim.body import body_model
from dadyn.sim.fins import mean_thrust, servo_amplitude
from dadyn.sim.params import DEFAULT_SENSOR_MODEL, DEFAULT_SETTINGS, HydroParams, SimSettings
from dadyn.sim.scenarios import make_program, steady_program
from dadyn.sim.sensors import simulate_imu, to_grid, wrap
from dadyn.sim.simulate import sensor_table, simulate_motion, streams

PAPER_TARGET_RMSE = {"vx": 0.033, "vy": 0.027, "wz": 0.10}
"""The paper's target-only RMSE (Micro-CAT): the scale the label noise is judged against."""


def closed_form_speed(
    descriptor: RobotDescriptor, hydro: HydroParams, amp: float, freq: float
) -> float:
    """Speed where the fins' mean thrust (all at zero offset) equals the surge drag [m/s]."""
    body = body_model(descriptor, hydro, DEFAULT_SETTINGS.blade_elements)
    a_servo = servo_amplitude(amp, freq, hydro.servo_lag)

    def balance(u: float) -> float:
        thrust = mean_thrust(
            body.fins,
            rho=hydro.rho,
            thrust_coefficient=hydro.thrust_coefficient,
            advance_ratio_zero=hydro.advance_ratio_zero,
            amp=a_servo,
            freq=freq,
            u_parallel=u,
        ).sum()
        return float(thrust - body.d_lin[0] * u - body.d_quad[0] * u * u)

    top = 2.0 * math.pi * freq * a_servo * float(body.fins.length.min()) * hydro.advance_ratio_zero
    return float(brentq(balance, 0.0, top))


def steady_speed(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    *,
    amp: float,
    freq: float,
    seconds: float = 60.0,
    settings: SimSettings = DEFAULT_SETTINGS,
) -> float:
    """Simulated cycle-mean surge speed after ``seconds`` of a constant forward gait [m/s]."""
    program = steady_program(descriptor, duration=seconds, amp=amp, freq=freq)
    sim = simulate_motion(
        descriptor,
        hydro,
        program.commands(descriptor.sample_rate, descriptor.n_fins),
        settings=settings,
    )
    m = sim.motion
    cycles = max(1, math.floor(0.3 * seconds * freq))
    window = m.time >= m.time[-1] - cycles / freq
    return float(m.nu[window, 0].mean())


def speed_table(descriptor: RobotDescriptor, hydro: HydroParams) -> pd.DataFrame:
    """Steady forward speed at low, middle and top gaits (amplitude and frequency fractions)."""
    fin = descriptor.fins[0]
    a_max = fin.amplitude_range[1]
    f_lo, f_hi = fin.frequency_range
    rows = []
    for frac_a, frac_f in ((0.5, 0.25), (0.75, 0.5), (1.0, 0.75), (1.0, 1.0)):
        amp, freq = frac_a * a_max, f_lo + frac_f * (f_hi - f_lo)
        u = steady_speed(descriptor, hydro, amp=amp, freq=freq)
        rows.append(
            {
                "robot": descriptor.name,
                "A [rad]": amp,
                "f [Hz]": freq,
                "u sim [m/s]": u,
                "u closed form [m/s]": closed_form_speed(descriptor, hydro, amp, freq),
                "BL/s": u / descriptor.length,
            }
        )
    return pd.DataFrame(rows)


def label_errors(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    *,
    minutes: float = 10.0,
    seed: int = 0,
    settings: SimSettings = DEFAULT_SETTINGS,
) -> pd.DataFrame:
    """RMSE of the labels of a mixed program, split into noise and bandwidth parts.

    ``total``: label − true velocity. ``noise``: label − clean label (the recording's
    ``clean_*``, :mod:`dadyn.sim.labels`: what camera noise, dropouts and outliers do).
    ``bandwidth``: clean label − true velocity (the fin-frequency motion that 30 fps frames
    and the smoother cannot follow).
    All on the rows that have a label.
    """
    program = make_program("mixed", descriptor, duration=60.0 * minutes, seed=seed)
    commands = program.commands(descriptor.sample_rate, descriptor.n_fins)
    yaw0 = float(streams(seed)["initial"].uniform(-math.pi, math.pi))
    sim = simulate_motion(descriptor, hydro, commands, settings=settings, yaw=yaw0)
    table = sensor_table(descriptor, hydro, sim, seed, settings=settings)
    rows = []
    for c in ("vx", "vy", "wz"):
        ok = table[c].notna() & table[f"clean_{c}"].notna()
        label, truth, ref = table[c][ok], table[f"true_{c}"][ok], table[f"clean_{c}"][ok]
        rows.append(
            {
                "robot": descriptor.name,
                "component": c,
                "total": _rms(label - truth),
                "noise": _rms(label - ref),
                "bandwidth": _rms(ref - truth),
                "noise / paper RMSE": _rms(label - ref) / PAPER_TARGET_RMSE[c],
                "labelled rows": float(table[c].notna().mean()),
            }
        )
    return pd.DataFrame(rows)


def _rms(x: pd.Series | np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(np.asarray(x, dtype=float)))))


def _density(x: np.ndarray, rate: float, band: tuple[float, float]) -> float:
    """Median one-sided amplitude spectral density of ``x`` over ``band`` [unit/√Hz]."""
    f, p = welch(x, fs=rate, nperseg=min(x.size, 1024))
    sel = (f >= band[0]) & (f <= band[1])
    return float(np.sqrt(np.median(p[sel])))


def sensor_noise(
    descriptor: RobotDescriptor,
    hydro: HydroParams,
    *,
    minutes: float = 5.0,
    seed: int = 0,
) -> pd.DataFrame:
    """Simulated sensor errors at rest against the descriptor's (datasheet) figures.

    Noise densities are measured from the IMU-rate error (reading − truth − bias) by Welch's
    method between 1 Hz and 40 % of the rate; the 50 Hz figures are the canonical columns' spread
    at rest (the heading-frame acceleration carries the gravity that the attitude error leaks);
    roll/pitch as the std of the estimate error; heading as its drift per minute; pressure as
    the std of the error on the grid.
    """
    imu_spec = descriptor.sensors.imu
    program = steady_program(descriptor, duration=60.0 * minutes, amp=0.0, freq=1.0)
    commands = program.commands(descriptor.sample_rate, descriptor.n_fins)
    sim = simulate_motion(descriptor, hydro, commands)
    m = sim.motion
    rng = np.random.default_rng(seed)
    imu = simulate_imu(m, imu_spec, DEFAULT_SENSOR_MODEL, rng)
    band = (1.0, 0.4 * m.rate)
    gyro_err = imu.gyro - m.nu[:, 3:] - imu.gyro_bias
    acc_err = imu.acc_body - m.specific_force() - imu.acc_bias
    roll, pitch, yaw = m.euler()
    factor = round(m.rate / descriptor.sample_rate)
    gyro_grid = to_grid(imu.gyro, factor)
    heading_err = np.unwrap(wrap(imu.yaw - yaw))
    drift = abs(float(np.polyfit(m.time / 60.0, heading_err, 1)[0]))
    table = sensor_table(descriptor, hydro, sim, seed)
    depth = -(m.pos[::factor, 2] + (m.rotation()[::factor, 2, :] @ np.asarray(hydro.pressure_port)))
    p_true = DEFAULT_SENSOR_MODEL.p_atm + hydro.rho * G0 * depth
    p_spec = descriptor.sensors.pressure
    p_err = table["pressure"].to_numpy() - p_true
    deg = math.degrees
    rows = [
        (
            "gyro noise density [°/s/√Hz]",
            deg(imu_spec.gyro_noise_density),
            deg(np.mean([_density(gyro_err[:, k], m.rate, band) for k in range(3)])),
        ),
        (
            "acc noise density [µg/√Hz]",
            imu_spec.acc_noise_density / (1e-6 * G0),
            np.mean([_density(acc_err[:, k], m.rate, band) for k in range(3)]) / (1e-6 * G0),
        ),
        (
            "gyro std at 50 Hz, bias removed [°/s]",
            float("nan"),
            deg(float(np.std(gyro_grid - gyro_grid.mean(axis=0), axis=0).mean())),
        ),
        (
            "acc std at 50 Hz, heading frame, mean removed [m/s²]",
            float("nan"),
            float(table[["acc_x", "acc_y", "acc_z"]].std().mean()),
        ),
        (
            "roll/pitch error std [°]",
            deg(imu_spec.attitude_noise),
            deg(float(np.std(np.r_[imu.roll - roll, imu.pitch - pitch]))),
        ),
        ("heading drift [°/min]", float("nan"), deg(drift)),
        ("pressure noise std [Pa]", p_spec.noise, float(np.std(p_err - p_err.mean()))),
    ]
    return pd.DataFrame(
        [
            {"robot": descriptor.name, "figure": a, "datasheet": b, "simulated": c}
            for a, b, c in rows
        ]
    )


def gap_recordings(
    robots: Sequence[tuple[RobotDescriptor, HydroParams]],
    *,
    minutes: float = 20.0,
    seed: int = 0,
) -> list[list[Recording]]:
    """Per robot, the training recordings of its default dataset plan (``minutes`` in all)."""
    from dadyn.sim.dataset import dataset_plan
    from dadyn.sim.simulate import simulate_recording

    out = []
    for d, h in robots:
        recs = []
        for p in dataset_plan(minutes, seed, robot=d.name):
            if p.split != "train":
                continue
            program = make_program(p.scenario, d, duration=60.0 * p.minutes, seed=p.program_seed)
            recs.append(
                simulate_recording(
                    d, h, program, seed=p.seed, recording_id=p.recording_id, split=p.split
                )
            )
        out.append(recs)
    return out


def markdown(table: pd.DataFrame, digits: int = 4) -> str:
    """A DataFrame as a GitHub markdown table, numbers to ``digits`` significant figures."""

    def cell(v: object) -> str:
        if isinstance(v, float | np.floating):
            return "–" if not np.isfinite(v) else f"{v:.{digits}g}"
        return str(v)

    head = "| " + " | ".join(map(str, table.columns)) + " |"
    rule = "|" + "|".join("---" for _ in table.columns) + "|"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in table.itertuples(False)]
    return "\n".join([head, rule, *body])


def main(argv: Sequence[str] | None = None) -> None:
    """Print the tables of docs/simulator.md for a source and a target simulated robot."""
    import argparse

    from dadyn.sim.gap import feature_gap
    from dadyn.sim.robot import simulated_robot

    parser = argparse.ArgumentParser(prog="python -m dadyn.sim.calibrate", description=main.__doc__)
    parser.add_argument("source", help="simulated robot plugin name, e.g. ucat")
    parser.add_argument("target", help="simulated robot plugin name, e.g. microcat")
    args = parser.parse_args(argv)
    try:
        plugins = [simulated_robot(args.source), simulated_robot(args.target)]
    except ValueError as exc:
        parser.error(str(exc))
    robots = [(p.descriptor(), p.hydrodynamics()) for p in plugins]
    names = " vs ".join(d.name for d, _ in robots)
    print("## Speeds\n")
    print(markdown(pd.concat([speed_table(d, h) for d, h in robots])))
    print("\n## Label errors (RMSE)\n")
    print(markdown(pd.concat([label_errors(d, h) for d, h in robots])))
    print("\n## Sensor noise\n")
    print(markdown(pd.concat([sensor_noise(d, h) for d, h in robots])))
    print(f"\n## Gap (two-sample KS per feature, {names}, 20 min each)\n")
    a, b = gap_recordings(robots, minutes=20.0, seed=0)
    print(markdown(feature_gap(a, b)))


if __name__ == "__main__":
    main()
