"""The fused-odometry filter's per-update cost on one thread: one sample's propagation
(:meth:`~dadyn.odometry.OdometryFilter.predict`) and velocity update, the streaming path, and
one sample of :func:`~dadyn.odometry.run_filter` over a whole log (the compiled loop with a
depth update at 30 of 50 samples). Run with
``pytest benchmarks/test_odometry_speed.py --benchmark-enable -s``; the figures are printed
and stored in the benchmark's ``extra_info``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dadyn.odometry import OdometryConfig, OdometryFilter, initial_state, run_filter

N_LOG = 12_000


def _step(f: OdometryFilter) -> None:
    f.predict(0.02, 0.01)
    f.update_velocity(0.05, 0.0, None)


def _report(benchmark: Any, what: str, per: int = 1) -> None:
    stats = benchmark.stats.stats if benchmark.stats is not None else None
    if stats is not None:
        median_us = stats.median * 1e6 / per
        benchmark.extra_info.update(median_us_per_sample=median_us)
        print(f"\n{what}: median {median_us:.2f} µs per sample, min {stats.min * 1e6 / per:.2f}")


def test_one_streaming_update(benchmark: Any) -> None:
    config = OdometryConfig()
    f = OdometryFilter(config, initial_state(config))
    _step(f)
    benchmark.pedantic(_step, args=(f,), rounds=5000, iterations=1, warmup_rounds=500)
    _report(benchmark, "streaming predict + velocity update")


def test_log_per_sample(benchmark: Any) -> None:
    config = OdometryConfig()
    rng = np.random.default_rng(0)
    time = np.arange(N_LOG) * 0.02
    gyro = 0.01 + 1e-3 * rng.standard_normal(N_LOG)
    meas = np.full((N_LOG, 6), np.nan)
    var = np.full((N_LOG, 5), np.nan)
    meas[:, :2], var[:, :2] = [0.05, 0.0], 1e-3
    meas[::5, 3], var[:, 3] = 0.2, 1e-5
    state = initial_state(config)
    run_filter(time[:10], gyro[:10], meas[:10], var[:10], state, config)
    benchmark.pedantic(
        run_filter, args=(time, gyro, meas, var, state, config), rounds=20, iterations=1
    )
    _report(benchmark, "run_filter over a log", per=N_LOG)
