"""The exported graph: raw canonical samples in, body velocity in SI units out.

``RawWindowModel`` holds every step between the robot's sensors and its estimate, so nothing
of dadyn is needed beside it: the features of :mod:`dadyn.data.features` (yaw left out,
offsets as sin/cos), the feature scaling fitted on the run's training recordings, the encoder,
the head, and the way back to SI units. Feature construction and scaling run in float64, as
the run's own pipeline does, and the result is cast to float32 before the encoder.
"""

from __future__ import annotations

import re

import numpy as np
import torch
from torch import nn

from dadyn.data.schema import SENSOR_COLUMNS, fin_columns, fin_indices
from dadyn.models.si_heads import (
    STD_COLUMNS,
    VELOCITY_COLUMNS,
    AffineHead,
    GaussianHead,
    label_head,
    probe_head,
    regressor_head,
)

__all__ = [
    "STD_COLUMNS",
    "VELOCITY_COLUMNS",
    "AffineHead",
    "GaussianHead",
    "GyroYawRate",
    "RawFeatures",
    "RawWindowModel",
    "input_columns",
    "label_head",
    "probe_head",
    "regressor_head",
]

_TRIG = re.compile(r"(sin|cos)\((.+)\)")


def input_columns(feature_names: list[str]) -> list[str]:
    """The raw canonical columns ``feature_names`` are built from, in canonical order."""
    needed = {m.group(2) if (m := _TRIG.fullmatch(f)) else f for f in feature_names}
    per_fin = "fin_freq" not in needed
    order = [*SENSOR_COLUMNS, *fin_columns(max(fin_indices(needed) or [1]), per_fin_freq=per_fin)]
    missing = sorted(needed - set(order))
    if missing:
        raise ValueError(f"features {missing} are not built from canonical columns")
    return [c for c in order if c in needed]


class RawFeatures(nn.Module):
    """(B, T, C) raw samples (float64) → (B, T, F) scaled features (float32).

    The features are gathered from ``[raw, sin(raw[offsets]), cos(raw[offsets])]`` by one
    index, in ``feature_names`` order, then standardised by the training ``mean`` and
    ``scale`` (``(f − mean) / scale``, as :class:`sklearn.preprocessing.StandardScaler`).
    """

    def __init__(
        self, columns: list[str], feature_names: list[str], mean: np.ndarray, scale: np.ndarray
    ) -> None:
        super().__init__()
        trig = [c for f in feature_names if (m := _TRIG.fullmatch(f)) and (c := m.group(2))]
        trig_cols = list(dict.fromkeys(trig))
        pos = {c: k for k, c in enumerate(columns)}
        n, m = len(columns), len(trig_cols)
        gather = []
        for f in feature_names:
            match = _TRIG.fullmatch(f)
            if match is None:
                gather.append(pos[f])
            else:
                k = trig_cols.index(match.group(2))
                gather.append(n + k if match.group(1) == "sin" else n + m + k)
        self.register_buffer("trig_index", torch.tensor([pos[c] for c in trig_cols]))
        self.register_buffer("gather", torch.tensor(gather))
        self.register_buffer("mean", torch.from_numpy(np.asarray(mean, np.float64)))
        self.register_buffer("scale", torch.from_numpy(np.asarray(scale, np.float64)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        angles = x[..., self.trig_index]
        pool = torch.cat([x, torch.sin(angles), torch.cos(angles)], dim=-1)
        return ((pool[..., self.gather] - self.mean) / self.scale).float()


class RawWindowModel(nn.Module):
    """(B, T, C) raw canonical samples (float64) → the row's outputs (float32, SI): the
    features, then the row's graph form (:class:`~dadyn.experiment.RowGraph`: standardised
    windows to ``vx, vy, wz`` and, for a row with a variance, their stds)."""

    def __init__(self, features: RawFeatures, model: nn.Module) -> None:
        super().__init__()
        self.features = features
        self.model = model

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.model(self.features(x))


class GyroYawRate(nn.Module):
    """A window model whose wz is taken from the gyro, as the run's ``head.wz_from`` says
    (:mod:`dadyn.experiment.yaw_rate`): ``gyro-residual`` adds the window's last raw
    ``gyro_z`` [rad/s] to the model's wz (its learned residual, in SI), ``gyro`` outputs the
    last ``gyro_z`` as wz (and, for a model with stds, a NaN ``std_wz``, as the run saves)."""

    def __init__(self, model: nn.Module, gyro_column: int, wz_from: str) -> None:
        super().__init__()
        if wz_from not in ("gyro-residual", "gyro"):
            raise ValueError(f"wz_from must be gyro-residual or gyro, got {wz_from!r}")
        self.model = model
        self.gyro_column = gyro_column
        self.residual = wz_from == "gyro-residual"

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.model(x)
        gyro = x[:, -1, self.gyro_column : self.gyro_column + 1].float()
        wz = y[:, 2:3] + gyro if self.residual else gyro
        parts = [y[:, :2], wz]
        if y.shape[1] > 3:
            std_wz = y[:, 5:6] if self.residual else torch.full_like(gyro, float("nan"))
            parts += [y[:, 3:5], std_wz]
        return torch.cat(parts, dim=1)
