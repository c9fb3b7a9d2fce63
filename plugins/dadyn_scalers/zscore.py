"""The ``zscore`` scaler: each robot standardised by its own training statistics."""

from __future__ import annotations

from dadyn.data.scaler import Scaler, ScalerInput, Scaling, zscore
from dadyn.plugin import PluginConfig


class ZScoreConfig(PluginConfig):
    """The ``zscore`` scaler has no parameters."""


class ZScoreScaler(Scaler):
    """Per-robot standardisation, SI labels: the paper's set-up and dadyn's default.

    A 2 cm/s and a 20 cm/s robot, or a 1 m and a 3 m depth, meet the encoder on one scale, so
    the latent alignment is left with the dynamics rather than the units.
    """

    name = "zscore"
    Config = ZScoreConfig

    def __init__(self, config: ZScoreConfig | None = None) -> None:
        self.config = config or ZScoreConfig()

    def fit(self, source: ScalerInput, target: ScalerInput) -> tuple[Scaling, Scaling]:
        return zscore(source, scaler=self.name), zscore(target, scaler=self.name)
