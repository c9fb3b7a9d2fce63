"""A small MLP on the frozen latents, stopped early on the validation recordings."""

from __future__ import annotations

import copy
import warnings
from typing import Self

import numpy as np
from pydantic import Field
from sklearn.exceptions import ConvergenceWarning
from sklearn.neural_network import MLPRegressor
from sklearn.preprocessing import StandardScaler
from threadpoolctl import threadpool_limits

from dadyn.models.probe import Probe, check_fit_inputs, scaled_mse
from dadyn.plugin import PluginConfig


class MlpProbeConfig(PluginConfig):
    """Size, optimiser and early stopping of the MLP probe."""

    hidden: tuple[int, ...] = Field(
        default=(64, 64), min_length=1, description="hidden layer widths (ReLU)"
    )
    alpha: float = Field(default=1e-4, ge=0, description="L2 penalty on the weights")
    lr: float = Field(default=1e-3, gt=0, description="Adam learning rate")
    batch_size: int = Field(default=256, gt=0, description="minibatch size")
    max_epochs: int = Field(default=200, gt=0, description="passes over the training latents")
    patience: int = Field(
        default=10, gt=0, description="epochs without a better validation MSE before stopping"
    )
    seed: int = Field(default=0, description="weight initialisation and shuffling")


class MlpProbe(Probe):
    """Standardised latents → an MLP to standardised (vx, vy, wz).

    Trained with Adam one epoch at a time; the weights of the epoch with the lowest
    validation MSE are kept, and training stops ``patience`` epochs after it. ``stats`` holds
    that ``epoch`` and its ``val_mse`` (labels in units of their training std).
    """

    name = "mlp"
    Config = MlpProbeConfig

    def __init__(self, config: MlpProbeConfig | None = None) -> None:
        super().__init__()
        self.config = config if config is not None else MlpProbeConfig()
        self.val_curve: list[float] = []
        self._scaler: StandardScaler | None = None
        self._net: MLPRegressor | None = None
        self._y_mean = np.zeros(3)
        self._y_scale = np.ones(3)

    def fit(self, z: np.ndarray, y: np.ndarray, z_val: np.ndarray, y_val: np.ndarray) -> Self:
        check_fit_inputs(self.name, z, y, z_val, y_val)
        c = self.config
        self._scaler = StandardScaler().fit(z)
        self._y_mean, self._y_scale = y.mean(axis=0), y.std(axis=0) + 1e-12
        x, x_val = self._scaler.transform(z), self._scaler.transform(z_val)
        target = (y - self._y_mean) / self._y_scale
        net = MLPRegressor(
            hidden_layer_sizes=c.hidden,
            alpha=c.alpha,
            learning_rate_init=c.lr,
            batch_size=min(c.batch_size, len(z)),
            random_state=c.seed,
        )
        with threadpool_limits(limits=1):
            best = self._train(net, x, target, x_val, y_val)
        self._net = best[2]
        self.stats = {"epoch": float(best[0]), "val_mse": best[1]}
        return self

    def _train(
        self,
        net: MLPRegressor,
        x: np.ndarray,
        target: np.ndarray,
        x_val: np.ndarray,
        y_val: np.ndarray,
    ) -> tuple[int, float, MLPRegressor]:
        """Epochs until ``patience`` passes without a better validation MSE; the best one.

        One BLAS thread: the layers are small, and threads fighting over them are many
        times slower than one."""
        c = self.config
        best: tuple[int, float, MLPRegressor] | None = None
        self.val_curve = []
        for epoch in range(1, c.max_epochs + 1):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                net.partial_fit(x, target)
            pred = net.predict(x_val) * self._y_scale + self._y_mean
            mse = scaled_mse(y_val, pred, self._y_scale)
            self.val_curve.append(mse)
            if best is None or mse < best[1]:
                best = (epoch, mse, copy.deepcopy(net))
            elif epoch - best[0] >= c.patience:
                break
        assert best is not None
        return best

    def predict(self, z: np.ndarray) -> np.ndarray:
        if self._net is None or self._scaler is None:
            raise RuntimeError("the mlp probe is not fitted: call fit() first")
        with threadpool_limits(limits=1):
            out = self._net.predict(self._scaler.transform(z)).reshape(len(z), -1)
        return out * self._y_scale + self._y_mean
