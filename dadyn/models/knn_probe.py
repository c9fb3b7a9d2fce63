"""k-nearest-neighbour probe: a non-parametric read-out, k chosen on the validation recordings."""

from __future__ import annotations

from typing import Literal, Self

import numpy as np
from pydantic import Field, field_validator
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler

from dadyn.models.probe import Probe, check_fit_inputs, scaled_mse
from dadyn.plugin import PluginConfig


class KnnProbeConfig(PluginConfig):
    """The k grid searched on validation data, and how neighbours are weighted."""

    neighbours: tuple[int, ...] = Field(
        default=(1, 2, 4, 8, 16, 32, 64),
        min_length=1,
        description="k values tried; the one with the lowest validation MSE is kept "
        "(values above the number of training windows are skipped)",
    )
    weights: Literal["uniform", "distance"] = Field(
        default="distance", description="average the k labels alike, or by inverse distance"
    )

    @field_validator("neighbours")
    @classmethod
    def _positive(cls, value: tuple[int, ...]) -> tuple[int, ...]:
        if any(k < 1 for k in value):
            raise ValueError(f"every k must be at least 1, got {list(value)}")
        return value


class KnnProbe(Probe):
    """Standardised latents → the mean label of the k nearest training windows;
    ``stats`` is ``{"k": k}``, the k chosen on validation.

    It assumes nothing about the shape of the map from latents to velocity, so a gap between
    it and the linear probe says how much of that map is non-linear.
    """

    name = "knn"
    Config = KnnProbeConfig

    def __init__(self, config: KnnProbeConfig | None = None) -> None:
        super().__init__()
        self.config = config if config is not None else KnnProbeConfig()
        self.val_mse: dict[int, float] = {}
        self._model: Pipeline | None = None

    def fit(self, z: np.ndarray, y: np.ndarray, z_val: np.ndarray, y_val: np.ndarray) -> Self:
        check_fit_inputs(self.name, z, y, z_val, y_val)
        y_scale = y.std(axis=0) + 1e-12
        grid = [k for k in self.config.neighbours if k <= len(z)] or [len(z)]
        best: tuple[int, Pipeline] | None = None
        self.val_mse = {}
        for k in grid:
            model = make_pipeline(
                StandardScaler(), KNeighborsRegressor(n_neighbors=k, weights=self.config.weights)
            ).fit(z, y)
            self.val_mse[k] = scaled_mse(y_val, model.predict(z_val), y_scale)
            if best is None or self.val_mse[k] < self.val_mse[best[0]]:
                best = (k, model)
        assert best is not None
        self._model = best[1]
        self.stats = {"k": float(best[0])}
        return self

    def predict(self, z: np.ndarray) -> np.ndarray:
        if self._model is None:
            raise RuntimeError("the knn probe is not fitted: call fit() first")
        return np.asarray(self._model.predict(z))
