"""The built-in scalers, registered through entry points exactly as a third party's are.

``zscore`` (per-robot standardisation, the default), ``pooled`` (one standardisation for both
robots), ``source`` (the source's statistics for both) and ``similarity`` (dimensionless
features and labels from each robot's descriptor and fin commands). The core package never
imports this one.
"""

from dadyn_scalers.pooled import PooledConfig, PooledScaler
from dadyn_scalers.similarity import SimilarityConfig, SimilarityScaler, feature_group
from dadyn_scalers.source import SourceConfig, SourceScaler
from dadyn_scalers.zscore import ZScoreConfig, ZScoreScaler

__all__ = [
    "PooledConfig",
    "PooledScaler",
    "SimilarityConfig",
    "SimilarityScaler",
    "SourceConfig",
    "SourceScaler",
    "ZScoreConfig",
    "ZScoreScaler",
    "feature_group",
]
