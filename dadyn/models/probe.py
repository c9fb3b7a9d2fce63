"""The Probe interface: a read-out from frozen latents to the velocity labels."""

from __future__ import annotations

from abc import abstractmethod
from typing import Self

import numpy as np

from dadyn.plugin import Plugin


class Probe(Plugin):
    """Fits latents ``z`` (N × D) to labels ``y`` (N × 3: vx, vy, wz), choosing its own
    regularisation on the validation set."""

    @abstractmethod
    def fit(self, z: np.ndarray, y: np.ndarray, z_val: np.ndarray, y_val: np.ndarray) -> Self:
        """Fit on training latents and labels, selecting hyper-parameters on validation."""

    @abstractmethod
    def predict(self, z: np.ndarray) -> np.ndarray:
        """Predict labels (N × 3) for latents (N × D)."""
