"""The last steps of an on-board graph: from a network's standardised output back to SI units.

A row's network predicts standardised labels (its label scaler's ``(y − mean) / std``, of the
label divided by the robot's label scale). These modules fold that way back, and a linear
probe's standardise-then-ridge, into affine maps in float64, so that a row's graph form
(:meth:`dadyn.experiment.RowSpec.graph`) is one module from standardised windows to
``vx, vy, wz`` in m/s and rad/s (and their stds for a row that gives a variance).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

VELOCITY_COLUMNS: tuple[str, ...] = ("vx", "vy", "wz")
"""What every graph outputs first, in SI units."""

STD_COLUMNS: tuple[str, ...] = ("std_vx", "std_vy", "std_wz")
"""The predictive standard deviations a variance-giving row's graph outputs after the
velocity, in the same units."""


class AffineHead(nn.Module):
    """``y = z W^T + b`` in float64: a linear probe folded into one layer, or a regressor's
    last layer with its label de-standardisation, times the target's label scale."""

    def __init__(self, weight: np.ndarray, bias: np.ndarray) -> None:
        super().__init__()
        self.register_buffer("weight", torch.from_numpy(np.asarray(weight, np.float64)))
        self.register_buffer("bias", torch.from_numpy(np.asarray(bias, np.float64)))

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return (z.double() @ self.weight.T + self.bias).float()


def probe_head(
    mean: np.ndarray, scale: np.ndarray, coef: np.ndarray, intercept: np.ndarray, out: np.ndarray
) -> AffineHead:
    """A standardise-then-ridge probe as one affine map, times the label scale ``out``.

    ``((z − mean) / scale) C^T + c`` is ``z (C / scale)^T + (c − C · mean / scale)``.
    """
    coef = np.asarray(coef, np.float64)
    w = coef / np.asarray(scale, np.float64)
    b = np.asarray(intercept, np.float64) - w @ np.asarray(mean, np.float64)
    out = np.asarray(out, np.float64)
    return AffineHead(w * out[:, None], b * out)


def regressor_head(
    linear: nn.Linear, mean: np.ndarray, std: np.ndarray, out: np.ndarray
) -> AffineHead:
    """A baseline's last layer followed by ``y · std + mean`` (its label scaler), times ``out``."""
    w = linear.weight.detach().double().numpy()
    b = linear.bias.detach().double().numpy()
    s = np.asarray(std, np.float64) * np.asarray(out, np.float64)
    return AffineHead(w * s[:, None], b * s + np.asarray(mean, np.float64) * out)


def label_head(mean: np.ndarray, std: np.ndarray, out: np.ndarray) -> AffineHead:
    """``y · std + mean`` (a label scaler undone), times ``out``: the head of a network whose
    own last layer is not linear (a residual adapter)."""
    s = np.asarray(std, np.float64) * np.asarray(out, np.float64)
    return AffineHead(np.diag(s), np.asarray(mean, np.float64) * np.asarray(out, np.float64))


class ConstantHead(nn.Module):
    """(B, …) windows → (B, 3): the same ``vx, vy, wz`` for every window (a mean row)."""

    def __init__(self, value: np.ndarray) -> None:
        super().__init__()
        self.register_buffer("value", torch.from_numpy(np.asarray(value, np.float32)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.ones_like(x[:, 0, :1], dtype=torch.float32) * self.value


class FlatAffineHead(nn.Module):
    """(B, T, F) windows → ``AffineHead`` of the flattened (B, T·F) window: a linear model
    of every sample of the window (the ridge row)."""

    def __init__(self, head: AffineHead) -> None:
        super().__init__()
        self.head = head

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(x.flatten(1))


class GaussianHead(nn.Module):
    """(B, T, F) standardised windows → (B, 6): ``vx, vy, wz`` and ``std_vx, std_vy, std_wz``
    (float32, SI) of a network with ``mean_and_variance`` (the ensemble, or an adapter on it).

    The standardised mean and variance are mapped back as the run maps them: the mean by
    ``y · std + mean`` times the label scale ``out``, the std by ``√var · std · out`` times
    the run's calibration ``factor`` (ones without calibration).
    """

    def __init__(
        self,
        regressor: nn.Module,
        mean: np.ndarray,
        std: np.ndarray,
        out: np.ndarray,
        factor: np.ndarray,
    ) -> None:
        super().__init__()
        self.regressor = regressor
        out = np.asarray(out, np.float64)
        scale = np.asarray(std, np.float64) * out
        self.register_buffer("mean_scale", torch.from_numpy(scale))
        self.register_buffer("mean_shift", torch.from_numpy(np.asarray(mean, np.float64) * out))
        self.register_buffer("std_scale", torch.from_numpy(scale * np.asarray(factor, np.float64)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        mean, var = self.regressor.mean_and_variance(x)
        v = mean.double() * self.mean_scale + self.mean_shift
        s = var.double().sqrt() * self.std_scale
        return torch.cat([v, s], dim=1).float()
