"""Compare aligners and encoders over seeds: a grid of experiments and what it shows.

A :class:`CompareGrid` names the aligners, encoders, number of seeds and ablations on top of
one base experiment config. :func:`plan` turns it into *cells*, each one
:func:`~dadyn.experiment.run_experiment` and :func:`~dadyn.report.run_folder.write_run` into
``<out>/cells/<aligner>-<encoder>[-<variant>]-seed<k>/``; :func:`run_compare` runs the cells
that are not finished under the same resolved config (in separate processes when more than one
worker is asked for) and analyses them. The package is in three steps:

- :mod:`dadyn.compare.plan`: the grid, the cells and their resolved configs;
- :mod:`dadyn.compare.execute`: which cells are finished, the process pool, :func:`run_compare`;
- :mod:`dadyn.compare.analyse`: the mean ± std table, the paired differences from a
  reference aligner, the best combination, the divergences.

From the cells' ``results.csv`` the comparison writes (:mod:`dadyn.report.compare`), into
``<out>``:

- ``compare.csv`` / ``compare.md`` / ``compare.json``: mean ± sample std (ddof = 1) over
  seeds of RMSE and MAE per component, for every model row of Table I and every
  aligner × encoder × variant; ``compare.json`` also names the best combination
  (:data:`CRITERION`) and lists the cells and divergences;
- ``paired.csv``: every other aligner's paired difference from the reference aligner
  (``none`` by default), per encoder × variant × model × metric, over seeds × test recordings:
  mean, 95 % bootstrap CI, Wilcoxon signed-rank p, significance (:data:`PAIRED_TEST`);
- ``compare.png`` / ``compare.svg``: the zero-shot row's RMSE per component, with std bars;
- ``divergence.csv``: each aligner's own divergence between the robots' *test* latents
  (``embeddings.npz``), measured on the ``none`` cell of the same encoder and seed and on the
  aligner's own cell, through :meth:`Aligner.measure` (for DANN, whose loss is its own
  discriminator's, the balanced accuracy of a freshly trained domain classifier: 0.5 when the
  robots cannot be told apart).
"""

from dadyn.compare.analyse import (
    ALPHA,
    BOOTSTRAP_SEED,
    CRITERION,
    KEYS,
    MAX_LATENTS,
    PAIRED_COLUMNS,
    PAIRED_TEST,
    ZERO_SHOT,
    aligner_measure,
    best_combination,
    best_line,
    cell_results,
    divergence_table,
    paired_differences,
    paired_stats,
    paired_table,
    recording_scores,
    summary_table,
)
from dadyn.compare.execute import CellStatus, CompareResult, is_finished, run_compare
from dadyn.compare.plan import (
    ABLATIONS,
    DEFAULT_REFERENCE,
    FULL,
    Cell,
    CompareError,
    CompareGrid,
    cell_dir,
    plan,
    reference_aligner,
)

__all__ = [
    "ABLATIONS",
    "ALPHA",
    "BOOTSTRAP_SEED",
    "CRITERION",
    "DEFAULT_REFERENCE",
    "FULL",
    "KEYS",
    "MAX_LATENTS",
    "PAIRED_COLUMNS",
    "PAIRED_TEST",
    "ZERO_SHOT",
    "Cell",
    "CellStatus",
    "CompareError",
    "CompareGrid",
    "CompareResult",
    "aligner_measure",
    "best_combination",
    "best_line",
    "cell_dir",
    "cell_results",
    "divergence_table",
    "is_finished",
    "paired_differences",
    "paired_stats",
    "paired_table",
    "plan",
    "recording_scores",
    "reference_aligner",
    "run_compare",
    "summary_table",
]
