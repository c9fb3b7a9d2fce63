"""Linear probe: ridge regression on frozen latents, α chosen on the validation recordings."""

from __future__ import annotations

import warnings
from typing import Self

import numpy as np
from pydantic import Field
from scipy.linalg import LinAlgWarning
from sklearn.linear_model import Ridge
from sklearn.metrics import mean_squared_error
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler

from dadyn.models.probe import Probe, check_fit_inputs
from dadyn.plugin import PluginConfig


class LinearProbeConfig(PluginConfig):
    """The α grid searched on validation data."""

    alphas: tuple[float, ...] = Field(
        default=tuple(float(a) for a in np.logspace(-4, 3, 15)),
        min_length=1,
        description="ridge penalties tried; the one with the lowest validation MSE is kept",
    )


class LinearProbe(Probe):
    """Standardised latents → ridge regression to (vx, vy, wz); ``stats`` is ``{"alpha": α}``,
    the penalty chosen on validation."""

    name = "linear"
    Config = LinearProbeConfig

    def __init__(self, config: LinearProbeConfig | None = None) -> None:
        super().__init__()
        self.config = config if config is not None else LinearProbeConfig()
        self.alpha: float | None = None
        self.val_mse: dict[float, float] = {}
        self._model: Pipeline | None = None

    def fit(self, z: np.ndarray, y: np.ndarray, z_val: np.ndarray, y_val: np.ndarray) -> Self:
        check_fit_inputs(self.name, z, y, z_val, y_val)
        y_scale = y.std(axis=0) + 1e-12
        best: tuple[float, Pipeline] | None = None
        for alpha in self.config.alphas:
            with warnings.catch_warnings():
                # The grid tries tiny penalties on purpose: the ill-conditioning scipy warns of
                # there is what the validation score then rules out.
                warnings.simplefilter("ignore", LinAlgWarning)
                model = make_pipeline(StandardScaler(), Ridge(alpha=alpha)).fit(z, y)
            mse = mean_squared_error(y_val / y_scale, model.predict(z_val) / y_scale)
            self.val_mse[alpha] = float(mse)
            if best is None or mse < self.val_mse[best[0]]:
                best = (alpha, model)
        assert best is not None
        self.alpha, self._model = best
        self.stats = {"alpha": self.alpha}
        return self

    def predict(self, z: np.ndarray) -> np.ndarray:
        if self._model is None:
            raise RuntimeError("the probe is not fitted: call fit() first")
        return np.asarray(self._model.predict(z))
