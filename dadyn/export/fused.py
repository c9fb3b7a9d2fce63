"""``FusedEstimator``: an exported velocity model streamed through the fused-odometry filter.

Each canonical sample goes to the :class:`~dadyn.export.estimator.Estimator`; the filter
(:mod:`dadyn.odometry`) propagates with the sample's heading rate (``gyro_y``, ``gyro_z``,
``roll``, ``pitch`` where the model reads them, else ``gyro_z``), updates with the velocity
estimate when there is one (its ``std_*`` where the row gives them, else the fixed
``velocity_std``) and with depth from ``pressure`` at the sensor's rate (the first sample of
each of its periods, as :func:`dadyn.odometry.fuse_table`), and returns the
:class:`~dadyn.odometry.Odometry` at the sample. :meth:`FusedEstimator.fix` adds a position
fix (a camera pose, an acoustic fix) when one comes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from dadyn.export.estimator import Estimator, Velocity
from dadyn.odometry import Odometry, OdometryConfig, OdometryFilter, initial_state


class FusedEstimator:
    """``estimator`` and the filter, one sample at a time, from the pose ``start`` (x, y [m],
    heading [rad]; the origin by default)."""

    def __init__(
        self,
        estimator: Estimator,
        config: OdometryConfig | None = None,
        *,
        start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        self.estimator = estimator
        self.config = config or OdometryConfig()
        self.dt = 1.0 / estimator.sample_rate
        self.start = start
        cols = estimator.columns
        self._at = {
            c: cols.index(c) for c in ("gyro_y", "gyro_z", "roll", "pitch", "pressure") if c in cols
        }
        if "gyro_z" not in self._at:
            raise ValueError("the model does not read gyro_z, which the filter propagates with")
        self.filter: OdometryFilter | None = None
        self._rate = 0.0
        self._n = -1
        self._depth_period = -1
        self.velocity: Velocity | None = None
        """The last sample's velocity estimate (None: none at that sample)."""

    def _heading_rate(self, row: np.ndarray) -> float:
        a = self._at
        if all(c in a for c in ("gyro_y", "roll", "pitch")):
            roll, pitch = row[a["roll"]], row[a["pitch"]]
            rate = (row[a["gyro_y"]] * math.sin(roll) + row[a["gyro_z"]] * math.cos(roll)) / (
                math.cos(pitch)
            )
        else:
            rate = row[a["gyro_z"]]
        return float(rate) if math.isfinite(rate) else self._rate

    def update(self, sample: Mapping[str, float] | Sequence[float] | np.ndarray) -> Odometry | None:
        """Add one sample (as :meth:`Estimator.update` takes it); the fused estimate there, or
        None before the first velocity estimate (where the filter starts, at ``start``)."""
        row = self.estimator.sample_row(sample)
        self.velocity = v = self.estimator.update(row)
        self._n += 1
        pressure = float(row[self._at["pressure"]]) if "pressure" in self._at else math.nan
        depth = self.config.depth(pressure) if math.isfinite(pressure) else math.nan
        if self.filter is None:
            if v is None:
                self._rate = self._heading_rate(row)
                return None
            d0 = depth if math.isfinite(depth) else 0.0
            state = initial_state(self.config, *self.start, depth=d0, velocity=(v.vx, v.vy))
            self.filter = OdometryFilter(self.config, state)
        else:
            self.filter.predict(self.dt, self._rate)
        self._rate = self._heading_rate(row)
        if v is not None:
            stds = (getattr(v, "std_vx", None), getattr(v, "std_vy", None))
            var = None if None in stds else (float(stds[0]) ** 2, float(stds[1]) ** 2)
            self.filter.update_velocity(v.vx, v.vy, var)
        period = math.floor(self._n * self.dt * self.config.pressure_rate + 1e-9)
        if math.isfinite(depth) and period != self._depth_period:
            self.filter.update_depth(depth)
            self._depth_period = period
        return self.filter.odometry

    def fix(self, x: float, y: float) -> bool:
        """A position fix [m] at the last sample; False when the gate drops it (or no sample
        has come yet)."""
        return self.filter is not None and self.filter.update_fix(x, y)

    def reset(self) -> None:
        """Empty the estimator's buffer and start the filter again at ``start``."""
        self.estimator.reset()
        self.filter = None
        self._n = -1
        self._depth_period = -1
