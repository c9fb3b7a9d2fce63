"""An experiment: two robots, an encoder, an aligner and a probe → the paper's Table I.

``ExperimentConfig`` names each component as ``{name, params}``; :func:`resolve_config`
validates every ``params`` against that plugin's ``Config`` (errors located as
``aligner.params.sigma``). :func:`run_experiment` fits each row spec (:mod:`.rows`; by
default the paper's five, :data:`PAPER_ROWS`) and scores it on every target test recording.
"""

from dadyn.experiment.baseline_rows import (
    BASELINE_ROWS,
    GYRO,
    MEAN,
    RIDGE,
    GyroRow,
    MeanRow,
    RidgeRow,
)
from dadyn.experiment.budget import apply_label_budget
from dadyn.experiment.config import (
    PAPER_REGRESSOR,
    Component,
    ExperimentConfig,
    TargetLabels,
    resolve_config,
)
from dadyn.experiment.context import (
    ALIGNER,
    AUTOENCODER,
    Domain,
    RowContext,
    TrainedAutoencoder,
    build_autoencoder,
)
from dadyn.experiment.row_set import RowSet, resolve_rows
from dadyn.experiment.rows import (
    ADAPTED,
    AE_JOINT_HEAD,
    AE_SOURCE_HEAD,
    AE_TARGET_HEAD,
    FEW_SHOT_ROWS,
    FINE_TUNED,
    HEAD_FINE_TUNED,
    JOINT_SUPERVISED,
    JOINT_UP_WEIGHTED,
    MODELS,
    PAPER_ROWS,
    SOURCE_ONLY,
    TARGET_ONLY,
    ZERO_SHOT,
    AdapterRow,
    FineTuneRow,
    FittedRow,
    ProbeRow,
    RowSpec,
    SupervisedRow,
    build_regressor,
)
from dadyn.experiment.run import (
    Results,
    label_scales,
    load_dataset,
    run_experiment,
    seed_everything,
)

__all__ = [
    "ADAPTED",
    "AE_JOINT_HEAD",
    "AE_SOURCE_HEAD",
    "AE_TARGET_HEAD",
    "ALIGNER",
    "AUTOENCODER",
    "BASELINE_ROWS",
    "FEW_SHOT_ROWS",
    "FINE_TUNED",
    "GYRO",
    "HEAD_FINE_TUNED",
    "JOINT_SUPERVISED",
    "JOINT_UP_WEIGHTED",
    "MEAN",
    "MODELS",
    "PAPER_REGRESSOR",
    "PAPER_ROWS",
    "RIDGE",
    "SOURCE_ONLY",
    "TARGET_ONLY",
    "ZERO_SHOT",
    "AdapterRow",
    "Component",
    "Domain",
    "ExperimentConfig",
    "FineTuneRow",
    "FittedRow",
    "GyroRow",
    "MeanRow",
    "ProbeRow",
    "Results",
    "RidgeRow",
    "RowContext",
    "RowSet",
    "RowSpec",
    "SupervisedRow",
    "TargetLabels",
    "TrainedAutoencoder",
    "apply_label_budget",
    "build_autoencoder",
    "build_regressor",
    "label_scales",
    "load_dataset",
    "resolve_config",
    "resolve_rows",
    "run_experiment",
    "seed_everything",
]
