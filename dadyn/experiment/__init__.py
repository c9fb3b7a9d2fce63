"""An experiment: two robots, an encoder, an aligner and a probe → the paper's Table I.

``ExperimentConfig`` names each component as ``{name, params}``; :func:`resolve_config`
validates every ``params`` against that plugin's ``Config`` (errors located as
``aligner.params.sigma``). :func:`run_experiment` fits each row spec (:mod:`.rows`; by
default the paper's five, :data:`PAPER_ROWS`) and scores it on every target test recording.

The names below are imported on first use (PEP 562), so that importing one submodule
(``dadyn.experiment.config``, which the CLI's help reads) does not pull in torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dadyn.lazy import lazy_exports

if TYPE_CHECKING:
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
    from dadyn.experiment.row_graph import RowGraph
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

_EXPORTS: dict[str, str] = {
    "ADAPTED": "dadyn.experiment.rows",
    "AE_JOINT_HEAD": "dadyn.experiment.rows",
    "AE_SOURCE_HEAD": "dadyn.experiment.rows",
    "AE_TARGET_HEAD": "dadyn.experiment.rows",
    "ALIGNER": "dadyn.experiment.context",
    "AUTOENCODER": "dadyn.experiment.context",
    "AdapterRow": "dadyn.experiment.rows",
    "BASELINE_ROWS": "dadyn.experiment.baseline_rows",
    "Component": "dadyn.experiment.config",
    "Domain": "dadyn.experiment.context",
    "ExperimentConfig": "dadyn.experiment.config",
    "FEW_SHOT_ROWS": "dadyn.experiment.rows",
    "FINE_TUNED": "dadyn.experiment.rows",
    "FineTuneRow": "dadyn.experiment.rows",
    "FittedRow": "dadyn.experiment.rows",
    "GYRO": "dadyn.experiment.baseline_rows",
    "GyroRow": "dadyn.experiment.baseline_rows",
    "HEAD_FINE_TUNED": "dadyn.experiment.rows",
    "JOINT_SUPERVISED": "dadyn.experiment.rows",
    "JOINT_UP_WEIGHTED": "dadyn.experiment.rows",
    "MEAN": "dadyn.experiment.baseline_rows",
    "MODELS": "dadyn.experiment.rows",
    "MeanRow": "dadyn.experiment.baseline_rows",
    "PAPER_REGRESSOR": "dadyn.experiment.config",
    "PAPER_ROWS": "dadyn.experiment.rows",
    "ProbeRow": "dadyn.experiment.rows",
    "RIDGE": "dadyn.experiment.baseline_rows",
    "Results": "dadyn.experiment.run",
    "RidgeRow": "dadyn.experiment.baseline_rows",
    "RowContext": "dadyn.experiment.context",
    "RowGraph": "dadyn.experiment.row_graph",
    "RowSet": "dadyn.experiment.row_set",
    "RowSpec": "dadyn.experiment.rows",
    "SOURCE_ONLY": "dadyn.experiment.rows",
    "SupervisedRow": "dadyn.experiment.rows",
    "TARGET_ONLY": "dadyn.experiment.rows",
    "TargetLabels": "dadyn.experiment.config",
    "TrainedAutoencoder": "dadyn.experiment.context",
    "ZERO_SHOT": "dadyn.experiment.rows",
    "apply_label_budget": "dadyn.experiment.budget",
    "build_autoencoder": "dadyn.experiment.context",
    "build_regressor": "dadyn.experiment.rows",
    "label_scales": "dadyn.experiment.run",
    "load_dataset": "dadyn.experiment.run",
    "resolve_config": "dadyn.experiment.config",
    "resolve_rows": "dadyn.experiment.row_set",
    "run_experiment": "dadyn.experiment.run",
    "seed_everything": "dadyn.experiment.run",
}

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
    "RowGraph",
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

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
