"""Compare aligners and encoders over seeds: a grid of experiments and what it shows.

A :class:`CompareGrid` names the aligners, encoders, number of seeds, ablations and swept
config keys (``grid``) on top of one base experiment config; :mod:`dadyn.compare.presets` names
the grids the docs report. :func:`plan` turns it into *cells*, each one
:func:`~dadyn.experiment.run_experiment` and :func:`~dadyn.report.run_folder.write_run` into
``<out>/cells/<aligner>-<encoder>[-<variant>]-seed<k>/`` (the variant names the ablation and
the swept keys' values); :func:`run_compare` runs the cells that are not finished under the
same resolved config (in separate processes when more than one worker is asked for) and
analyses them. The package is in steps:

- :mod:`dadyn.compare.plan`: the grid, the cells and their resolved configs;
- :mod:`dadyn.compare.execute`: which cells are finished, the process pool, :func:`run_compare`;
- :mod:`dadyn.compare.analyse`: the mean ± std table, the paired differences from a
  reference aligner, the best combination, the divergences;
- :mod:`dadyn.compare.sensitivity`: each swept key's errors per value (mean, t-interval);
- :mod:`dadyn.compare.selection`: label-free selection scores per cell (:mod:`dadyn.selection`)
  and their Spearman ρ against the true target error.

From the cells' ``results.csv`` the comparison writes (:mod:`dadyn.compare.outputs`), into
``<out>``:

- ``compare.csv`` / ``compare.md`` / ``compare.json``: mean ± sample std (ddof = 1) over
  seeds of RMSE and MAE per component, for every model row of Table I and every
  aligner × encoder × variant; ``compare.json`` also names the best combination
  (:data:`CRITERION`) and lists the cells and divergences;
- ``paired.csv``: every other aligner's paired difference from the reference aligner
  (``none`` by default), per encoder × variant × model × metric, over seeds × test recordings:
  mean, 95 % bootstrap CI, Wilcoxon signed-rank p, significance (:data:`PAIRED_TEST`);
- ``compare.png`` / ``compare.svg``: the zero-shot row's RMSE per component, with std bars;
- ``sensitivity.csv``, ``sensitivity-<key>.png`` / ``.svg`` (with swept keys) and a section of
  ``compare.md``: each swept key's RMSE per value, mean and 95 % t-interval over seeds;
- ``selection.csv`` / ``selection_rho.csv`` / ``selection.md``: each cell's label-free scores
  of its zero-shot model and true target RMSE vx; each score's Spearman ρ and pick;
- ``divergence.csv``: each aligner's own divergence between the robots' *test* latents
  (``embeddings.npz``), measured on the ``none`` cell of the same encoder and seed and on the
  aligner's own cell, through :meth:`Aligner.measure` (for DANN, whose loss is its own
  discriminator's, the balanced accuracy of a freshly trained domain classifier: 0.5 when the
  robots cannot be told apart).

The names below are imported on first use, so that importing one step (e.g.
:mod:`dadyn.compare.presets`) does not pull in the analysis, the executor or the plots.
:func:`plan` alone is bound at import: the submodule of the same name would otherwise shadow
it once any step imports that submodule.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dadyn.compare.plan import plan
from dadyn.lazy import lazy_exports

if TYPE_CHECKING:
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
    from dadyn.compare.execute import (
        CellStatus,
        CompareResult,
        is_finished,
        run_compare,
    )
    from dadyn.compare.plan import (
        ABLATIONS,
        DEFAULT_REFERENCE,
        FULL,
        MAX_CELLS,
        Cell,
        CompareError,
        CompareGrid,
        cell_dir,
        grid_points,
        is_ablation,
        reference_aligner,
        variant_name,
    )
    from dadyn.compare.presets import (
        DEFAULT_PRESET,
        PRESETS,
        Preset,
        resolve_axes,
    )
    from dadyn.compare.selection import (
        selection_ranks,
        selection_table,
    )
    from dadyn.compare.sensitivity import (
        sensitivity_table,
        swept_keys,
    )

_EXPORTS: dict[str, str] = {
    "ALPHA": "dadyn.compare.analyse",
    "BOOTSTRAP_SEED": "dadyn.compare.analyse",
    "CRITERION": "dadyn.compare.analyse",
    "KEYS": "dadyn.compare.analyse",
    "MAX_LATENTS": "dadyn.compare.analyse",
    "PAIRED_COLUMNS": "dadyn.compare.analyse",
    "PAIRED_TEST": "dadyn.compare.analyse",
    "ZERO_SHOT": "dadyn.compare.analyse",
    "aligner_measure": "dadyn.compare.analyse",
    "best_combination": "dadyn.compare.analyse",
    "best_line": "dadyn.compare.analyse",
    "cell_results": "dadyn.compare.analyse",
    "divergence_table": "dadyn.compare.analyse",
    "paired_differences": "dadyn.compare.analyse",
    "paired_stats": "dadyn.compare.analyse",
    "paired_table": "dadyn.compare.analyse",
    "recording_scores": "dadyn.compare.analyse",
    "summary_table": "dadyn.compare.analyse",
    "CellStatus": "dadyn.compare.execute",
    "CompareResult": "dadyn.compare.execute",
    "is_finished": "dadyn.compare.execute",
    "run_compare": "dadyn.compare.execute",
    "ABLATIONS": "dadyn.compare.plan",
    "DEFAULT_REFERENCE": "dadyn.compare.plan",
    "FULL": "dadyn.compare.plan",
    "MAX_CELLS": "dadyn.compare.plan",
    "Cell": "dadyn.compare.plan",
    "CompareError": "dadyn.compare.plan",
    "CompareGrid": "dadyn.compare.plan",
    "cell_dir": "dadyn.compare.plan",
    "grid_points": "dadyn.compare.plan",
    "is_ablation": "dadyn.compare.plan",
    "reference_aligner": "dadyn.compare.plan",
    "variant_name": "dadyn.compare.plan",
    "DEFAULT_PRESET": "dadyn.compare.presets",
    "PRESETS": "dadyn.compare.presets",
    "Preset": "dadyn.compare.presets",
    "resolve_axes": "dadyn.compare.presets",
    "selection_ranks": "dadyn.compare.selection",
    "selection_table": "dadyn.compare.selection",
    "sensitivity_table": "dadyn.compare.sensitivity",
    "swept_keys": "dadyn.compare.sensitivity",
}

__all__ = [
    "ABLATIONS",
    "ALPHA",
    "BOOTSTRAP_SEED",
    "CRITERION",
    "DEFAULT_PRESET",
    "DEFAULT_REFERENCE",
    "FULL",
    "KEYS",
    "MAX_CELLS",
    "MAX_LATENTS",
    "PAIRED_COLUMNS",
    "PAIRED_TEST",
    "PRESETS",
    "ZERO_SHOT",
    "Cell",
    "CellStatus",
    "CompareError",
    "CompareGrid",
    "CompareResult",
    "Preset",
    "aligner_measure",
    "best_combination",
    "best_line",
    "cell_dir",
    "cell_results",
    "divergence_table",
    "grid_points",
    "is_ablation",
    "is_finished",
    "paired_differences",
    "paired_stats",
    "paired_table",
    "plan",
    "recording_scores",
    "reference_aligner",
    "resolve_axes",
    "run_compare",
    "selection_ranks",
    "selection_table",
    "sensitivity_table",
    "summary_table",
    "swept_keys",
    "variant_name",
]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
