"""The ``source`` scaler: the target scaled with the source's statistics."""

from __future__ import annotations

from dadyn.data.scaler import Scaler, ScalerInput, Scaling, zscore
from dadyn.plugin import PluginConfig


class SourceConfig(PluginConfig):
    """The ``source`` scaler has no parameters."""


class SourceScaler(Scaler):
    """Both robots standardised by the source's training statistics, SI labels.

    What a practitioner does who trains a model on one robot and deploys it on another as it
    is: the baseline that shows what per-robot scaling (``zscore``) already buys.
    """

    name = "source"
    Config = SourceConfig

    def __init__(self, config: SourceConfig | None = None) -> None:
        self.config = config or SourceConfig()

    def fit(self, source: ScalerInput, target: ScalerInput) -> tuple[Scaling, Scaling]:
        fitted = zscore(source, scaler=self.name)
        return fitted, fitted
