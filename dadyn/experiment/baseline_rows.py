"""Rows that need no network: what every learned row is shown beside.

- ``gyro``: wz is the window's last ``gyro_z``, read back in SI through the robot's scaling;
  vx and vy are not given (NaN, shown as such). The one-line IMU estimator.
- ``mean``: the source's mean training label (in the heads' units, so that a dimensionless
  scaler carries it to the target's scale): the no-information floor.
- ``ridge``: a ridge regression on the standardised, flattened window, fitted on the target's
  labelled training windows, its penalty chosen by generalised cross-validation per
  component: the linear peer of the target-only CNN.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from sklearn.linear_model import RidgeCV
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler

from dadyn.data.windows import WindowSet
from dadyn.experiment.context import RowContext
from dadyn.experiment.row_graph import RowGraph, Weights
from dadyn.experiment.rows import FittedRow, RowSpec
from dadyn.experiment.yaw_rate import last_gyro
from dadyn.models.si_heads import ConstantHead, FlatAffineHead, probe_head

GYRO = "gyro"
MEAN = "mean"
RIDGE = "ridge"
RIDGE_ALPHAS: tuple[float, ...] = tuple(float(a) for a in np.logspace(-2, 5, 15))
"""The ridge penalties tried (on standardised inputs)."""


@dataclass(frozen=True)
class GyroRow(RowSpec):
    """wz = the last sample's ``gyro_z`` (in the heads' units); no vx, vy."""

    predicts: ClassVar[tuple[str, ...]] = ("wz",)
    learns: ClassVar[bool] = False

    def fit(self, ctx: RowContext) -> FittedRow:
        def predict(ws: WindowSet) -> np.ndarray:
            out = np.full((len(ws), 3), np.nan, dtype=np.float32)
            out[:, 2] = last_gyro(ctx.domain(ws), ws) / float(ctx.divisor(ws)[2])
            return out

        return FittedRow(predict=predict)


def _labels(ctx: RowContext, windows: list[WindowSet]) -> np.ndarray:
    return np.concatenate([(ws.y() / ctx.divisor(ws)).numpy() for ws in windows])


@dataclass(frozen=True)
class MeanRow(RowSpec):
    """The mean label of ``trains_on``'s labelled training windows, for every window."""

    def fit(self, ctx: RowContext) -> FittedRow:
        mean = self._mean(ctx)
        return FittedRow(
            predict=lambda ws: np.tile(mean, (len(ws), 1)),
            stats={f"mean_{c}": float(v) for c, v in zip(("vx", "vy", "wz"), mean, strict=True)},
        )

    def _mean(self, ctx: RowContext) -> np.ndarray:
        mean = _labels(ctx, [ws.labelled() for ws in ctx.windows(self.trains_on, "train")])
        return mean.mean(axis=0).astype(np.float32)

    has_graph: ClassVar[bool] = True

    def graph(self, ctx: RowContext, weights: Weights, stats: Mapping[str, float]) -> RowGraph:
        value = self._mean(ctx).astype(np.float64) * ctx.label_scales["target"]
        return RowGraph(ConstantHead(value).eval(), "none")


@dataclass(frozen=True)
class RidgeRow(RowSpec):
    """Ridge regression on the flattened window (each of its T·F inputs standardised),
    fitted on ``trains_on``'s labelled training windows; the penalty per component from
    :data:`RIDGE_ALPHAS` by efficient leave-one-out (scikit-learn's ``RidgeCV``)."""

    def _fitted(self, ctx: RowContext) -> Pipeline:
        windows = [ws.labelled() for ws in ctx.windows(self.trains_on, "train")]
        x = np.concatenate([ws.x().flatten(1).numpy() for ws in windows]).astype(np.float64)
        model = make_pipeline(StandardScaler(), RidgeCV(alphas=RIDGE_ALPHAS, alpha_per_target=True))
        return model.fit(x, _labels(ctx, windows))

    has_graph: ClassVar[bool] = True

    def graph(self, ctx: RowContext, weights: Weights, stats: Mapping[str, float]) -> RowGraph:
        model = self._fitted(ctx)
        scaler, ridge = model[0], model[-1]
        head = probe_head(
            scaler.mean_, scaler.scale_, ridge.coef_, ridge.intercept_, ctx.label_scales["target"]
        )
        return RowGraph(FlatAffineHead(head).eval(), "none")

    def fit(self, ctx: RowContext) -> FittedRow:
        model = self._fitted(ctx)
        alphas = np.atleast_1d(model[-1].alpha_)

        def predict(ws: WindowSet) -> np.ndarray:
            return model.predict(ws.x().flatten(1).numpy().astype(np.float64)).astype(np.float32)

        return FittedRow(
            predict=predict,
            stats={f"alpha_{c}": float(a) for c, a in zip(("vx", "vy", "wz"), alphas, strict=True)},
        )


BASELINE_ROWS: tuple[RowSpec, ...] = (
    GyroRow(GYRO, ()),
    MeanRow(MEAN, ("source",)),
    RidgeRow(RIDGE, ("target",)),
)
"""The ``baselines`` row set: what needs no learning, or no more than a linear fit."""
