"""Canonical tables and recordings for the data tests."""

from __future__ import annotations

import numpy as np
import pandas as pd

from dadyn.data.recording import Recording, RecordingMeta
from dadyn.data.schema import SENSOR_COLUMNS, fin_columns


def canonical_table(
    n_rows: int = 50,
    *,
    n_fins: int = 4,
    sample_rate: float = 50.0,
    per_fin_freq: bool = False,
    labels: bool = True,
    poses: bool = True,
    seed: int = 0,
) -> pd.DataFrame:
    """A valid canonical table of random float64 values (NaN in some label and pose rows).

    The values are within the physical ranges of both built-in robots: pressure about 1.1 bar
    absolute, small angles, rates, accelerations and speeds, fin commands inside the ranges
    every fin of U-CAT and Micro-CAT allows.
    """
    rng = np.random.default_rng(seed)
    columns: dict[str, np.ndarray] = {"time": 10.0 + np.arange(n_rows) / sample_rate}
    for name in SENSOR_COLUMNS[1:]:
        columns[name] = 0.1 * rng.normal(size=n_rows)
    columns["pressure"] = 1.1e5 + 100.0 * rng.normal(size=n_rows)
    low = {"amp": 0.1, "offset": -0.04, "freq": 0.6}
    high = {"amp": 0.9, "offset": 0.04, "freq": 2.0}
    for name in fin_columns(n_fins, per_fin_freq=per_fin_freq):
        field = "freq" if name == "fin_freq" else name.split("_")[-1]
        columns[name] = rng.uniform(low[field], high[field], size=n_rows)
    extra = (["vx", "vy", "wz"] if labels else []) + (
        ["pose_x", "pose_y", "pose_yaw"] if poses else []
    )
    for name in extra:
        values = 0.1 * rng.normal(size=n_rows)
        values[rng.random(n_rows) < 0.3] = np.nan
        columns[name] = values
    return pd.DataFrame(columns)


def canonical_recording(
    recording_id: str = "run1",
    *,
    robot: str = "ucat",
    n_rows: int = 50,
    n_fins: int = 4,
    sample_rate: float = 50.0,
    seed: int = 0,
    **kwargs: bool,
) -> Recording:
    """A valid recording with a sidecar that matches its table."""
    meta = RecordingMeta(
        robot=robot,
        recording_id=recording_id,
        sample_rate=sample_rate,
        split="train",
        provenance={"simulator_seed": seed, "version": "0.1.0"},
    )
    table = canonical_table(n_rows, n_fins=n_fins, sample_rate=sample_rate, seed=seed, **kwargs)
    return Recording(meta=meta, table=table)
