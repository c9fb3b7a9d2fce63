"""Conformance checks for plugins of every group, for the plugin authors' own tests.

Each check is a plain function that raises :class:`AssertionError` with a message naming the
plugin and what it got wrong, so it drops into any test runner::

    from dadyn.testing import check_aligner, check_encoder, check_probe, check_robot, check_scaler
    # check_executor for an executors plugin, check_row_set for rows, check_preset for presets,
    # check_format for an input format (formats)

    def test_my_aligner_conforms() -> None:
        check_aligner(MyAligner)

    def test_my_encoder_conforms() -> None:
        check_encoder(MyEncoder, n_features=22, window=50)

Each checks what its group's base class declares (:class:`~dadyn.models.aligner.Aligner`,
:class:`~dadyn.models.encoder.Encoder`, :class:`~dadyn.models.probe.Probe`,
:class:`~dadyn.robot.Robot`, :class:`~dadyn.data.scaler.Scaler`,
:class:`~dadyn.execution.executor.Executor`, :class:`~dadyn.experiment.row_set.RowSet`,
:class:`~dadyn.preset.Preset`, :class:`~dadyn.importers.format.InputFormat`), after the
contract every plugin meets (``name``, a frozen ``Config`` that forbids unknown keys and
round-trips, ``from_config``).

What an aligner must show: a scalar loss, ≈ 0 for two samples of one distribution, growing
with a shift, a non-zero gradient to its inputs, the same value under the same seed, its
``stats`` a dict of numbers, and a Config that round-trips. "The loss goes down" proves none
of this. It is built as the experiment builds it, ``from_config(config, latent_dim=D)``.

The ≈ 0 and growth checks measure :meth:`~dadyn.models.aligner.Aligner.divergence` (the loss
itself unless the aligner overrides it, as an adversarial one does, whose loss is its
discriminator's cross-entropy). An aligner with trainable parameters has them fitted first
(Adam on the aligner's own parameters, minimising ``forward`` as the trainer does) and is
measured on fresh samples, so that a critic's overfitting does not pass for a divergence. An
aligner that deliberately aligns nothing (the ``none`` ablation) declares ``aligns = False``;
it must then return exactly 0, still attached to the graph.
"""

from dadyn.testing.aligners import SHIFTS, check_aligner, fit_aligner
from dadyn.testing.contract import check_config, check_contract
from dadyn.testing.encoders import check_encoder
from dadyn.testing.executors import check_executor, executor_job
from dadyn.testing.formats import check_format
from dadyn.testing.presets import check_preset
from dadyn.testing.probes import check_probe
from dadyn.testing.robots import check_robot
from dadyn.testing.row_sets import check_row_set
from dadyn.testing.scalers import check_scaler, scaler_inputs

__all__ = [
    "SHIFTS",
    "check_aligner",
    "check_config",
    "check_contract",
    "check_encoder",
    "check_executor",
    "check_format",
    "check_preset",
    "check_probe",
    "check_robot",
    "check_row_set",
    "check_scaler",
    "executor_job",
    "fit_aligner",
    "scaler_inputs",
]
