"""The Probe interface: a read-out from frozen latents to the velocity labels."""

from __future__ import annotations

from abc import abstractmethod
from typing import Self

import numpy as np

from dadyn.plugin import Plugin


class Probe(Plugin):
    """Fits latents ``z`` (N × D) to labels ``y`` (N × 3: vx, vy, wz), choosing its own
    regularisation on the validation set.

    What the experiment and the conformance checks (:func:`dadyn.testing.check_probe`) rely
    on, all declared here:

    - the constructor is ``(config=None)``, built by ``from_config(config)``;
    - :meth:`fit` returns the probe itself, fitted, and fills ``stats``;
    - :meth:`predict` maps (N, D) latents to (N, 3) labels;
    - ``stats``: what the fit chose (e.g. the linear probe's ``{"alpha": α}``), names to
      floats, reported with the results; empty until fitted.
    """

    stats: dict[str, float]

    def __init__(self) -> None:
        self.stats = {}

    @abstractmethod
    def fit(self, z: np.ndarray, y: np.ndarray, z_val: np.ndarray, y_val: np.ndarray) -> Self:
        """Fit on training latents and labels, selecting hyper-parameters on validation;
        return ``self``."""

    @abstractmethod
    def predict(self, z: np.ndarray) -> np.ndarray:
        """Predict labels (N × 3) for latents (N × D)."""


def check_fit_inputs(
    name: str, z: np.ndarray, y: np.ndarray, z_val: np.ndarray, y_val: np.ndarray
) -> None:
    """Refuse empty or mismatched training and validation sets in one line."""
    if len(z) == 0 or len(z_val) == 0:
        raise ValueError(f"the {name} probe needs training and validation samples")
    if len(z) != len(y) or len(z_val) != len(y_val):
        raise ValueError(
            f"the {name} probe got {len(z)} training latents for {len(y)} labels and "
            f"{len(z_val)} validation latents for {len(y_val)} labels"
        )


def scaled_mse(y_val: np.ndarray, pred: np.ndarray, y_scale: np.ndarray) -> float:
    """Validation MSE with each label divided by its training std, so that vx, vy and wz
    weigh alike when a probe picks its hyper-parameters."""
    return float(np.mean(((y_val - pred) / y_scale) ** 2))
