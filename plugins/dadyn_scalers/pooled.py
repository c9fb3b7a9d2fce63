"""The ``pooled`` scaler: one standardisation fitted on both robots' training features."""

from __future__ import annotations

import numpy as np

from dadyn.data.scaler import Scaler, ScalerInput, Scaling, standardisation
from dadyn.plugin import PluginConfig


class PooledConfig(PluginConfig):
    """The ``pooled`` scaler has no parameters."""


class PooledScaler(Scaler):
    """One mean and spread per column over the source's and the target's training samples
    together, SI labels: the robots keep their differences of scale in the features."""

    name = "pooled"
    Config = PooledConfig

    def __init__(self, config: PooledConfig | None = None) -> None:
        self.config = config or PooledConfig()

    def fit(self, source: ScalerInput, target: ScalerInput) -> tuple[Scaling, Scaling]:
        both = np.concatenate([source.features, target.features])
        mean, std = standardisation(
            both,
            source.feature_names,
            robot=f"{source.robot} + {target.robot}",
            scaler=self.name,
        )
        pooled = Scaling(offset=mean, scale=std)
        return pooled, pooled
