"""Label-free model selection over a comparison's cells (:mod:`dadyn.selection`): every cell's
scores of its zero-shot model, the true target error next to them, and how well each score
ranks the cells.

Each cell's run keeps what the scores need in ``selection_inputs.npz`` (its
``Results.selection_inputs``): every row's predictions on the source's validation windows and on
the target's training windows, with those windows' inputs and latents and the source labels.
"""

from __future__ import annotations

import hashlib
import io
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from dadyn.atomic import atomic_write_bytes
from dadyn.compare.plan import KEYS_OF_CELL, Cell, cell_dir
from dadyn.errors import DadynError
from dadyn.evaluate import YARDSTICKS, metric_name
from dadyn.experiment import ZERO_SHOT
from dadyn.progress import NullReporter, Reporter
from dadyn.run_folder import RunFolder
from dadyn.selection import DIAGNOSTICS, RANK_COLUMNS, SCORES, model_scores, rank_scores

SELECTION_MODEL = ZERO_SHOT
"""The model the scores rank: the row that sees no target label."""
TRUTH = "target_rmse_vx"
"""The true error the scores are ranked against: the model's target test RMSE vx against the
labels; :func:`truth_column` names it against another yardstick (``target_rmse_true_vx``)."""
MODEL_ID = "model_id"
"""A fingerprint of the cell's zero-shot model (:func:`model_fingerprint`): cells that share
it hold the same model."""
TRUTH_COLUMNS = [f"target_{metric_name('rmse', 'vx', y)}" for y in YARDSTICKS]
"""The zero-shot model's target test RMSE vx against each yardstick."""
SELECTION_COLUMNS = ["cell", *KEYS_OF_CELL, *SCORES, *DIAGNOSTICS, *TRUTH_COLUMNS, MODEL_ID]


def truth_column(yardstick: str = "labels") -> str:
    """The selection table's column of the error against ``yardstick`` that scores rank by."""
    return f"target_{metric_name('rmse', 'vx', yardstick)}"


RANKED_OVER = {
    "cells": "every cell (seed by seed)",
    "models": "every distinct model (cells with the same model_id, such as an aligner that "
    "λ_align = 0 switches off, count once)",
    "combinations": "seed means per combination (one that holds, seed by seed, the same models "
    "as an earlier one counts once)",
}


def write_selection_inputs(arrays: Mapping[str, np.ndarray], folder: Path) -> Path:
    """Write ``arrays`` (``Results.selection_inputs``) into ``folder`` as its
    ``selection_inputs.npz``, before its completion marker."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    folder.mkdir(parents=True, exist_ok=True)
    return atomic_write_bytes(RunFolder(folder).selection_inputs, buf.getvalue(), force=True)


def model_fingerprint(arrays: Mapping[str, np.ndarray], model: str) -> str:
    """``sha256:`` and 16 hex digits of a SHA-256 over ``model``'s predictions and the latents
    in a cell's selection inputs; empty when ``arrays`` holds no predictions of ``model``.

    Two cells that trained the same network on the same data give byte-identical arrays, so
    they share the fingerprint; any difference in weights shows in the predictions.
    """
    keys = sorted(k for k in arrays if k.endswith(f"/pred/{model}") or k.endswith("/latents"))
    if not any(k.endswith(f"/pred/{model}") for k in keys):
        return ""
    digest = hashlib.sha256()
    for key in keys:
        value = np.ascontiguousarray(arrays[key])
        digest.update(f"{key}:{value.dtype.str}:{value.shape}".encode())
        digest.update(value.tobytes())
    return "sha256:" + digest.hexdigest()[:16]


def _truth(folder: Path, model: str) -> dict[str, float]:
    """``model``'s RMSE vx against each yardstick (NaN for one the cell did not score)."""
    table = pd.read_csv(RunFolder(folder).results_csv)
    row = table[table["model"] == model]
    return {
        truth_column(y): float(row[col].iloc[0])
        if len(row) and (col := metric_name("rmse", "vx", y)) in table.columns
        else float("nan")
        for y in YARDSTICKS
    }


def selection_table(
    out: Path,
    cells: Sequence[Cell],
    *,
    model: str = SELECTION_MODEL,
    reporter: Reporter | None = None,
) -> pd.DataFrame:
    """:data:`SELECTION_COLUMNS`: every finished cell's label-free scores of ``model``
    (:func:`dadyn.selection.model_scores`, the domain classifier's folds seeded by the cell's
    seed), its true target RMSE vx and its :data:`MODEL_ID`; a cell without the model's
    predictions, or with too few windows to weigh, gets NaN scores (and, without predictions,
    an empty id)."""
    reporter = reporter or NullReporter()
    reporter.start("selection", len(cells))
    rows = []
    for cell in cells:
        folder = cell_dir(out, cell)
        with np.load(RunFolder(folder).selection_inputs) as npz:
            arrays = {k: npz[k] for k in npz.files}
        try:
            scores = model_scores(arrays, model, seed=cell.seed)
        except (KeyError, ValueError):
            scores = dict.fromkeys((*SCORES, *DIAGNOSTICS), float("nan"))
        keys = {k: getattr(cell, k) for k in KEYS_OF_CELL}
        rows.append(
            {
                "cell": cell.key,
                **keys,
                **scores,
                **_truth(folder, model),
                MODEL_ID: model_fingerprint(arrays, model),
            }
        )
        reporter.advance("selection", {})
    reporter.end("selection")
    return pd.DataFrame(rows, columns=SELECTION_COLUMNS)


def selection_ranks(table: pd.DataFrame, yardstick: str = "labels") -> pd.DataFrame:
    """Each score's Spearman ρ against the zero-shot RMSE vx on ``yardstick``
    (:func:`truth_column`) and its pick (:data:`RANK_COLUMNS`),
    over every cell, over every distinct model and over each distinct combination's seed
    means (column ``over``, the keys of :data:`RANKED_OVER`).

    A model is a non-empty :data:`MODEL_ID`, ranked at its first cell (a cell without an id
    counts on its own). A combination whose cells hold, seed by seed, the same models as an
    earlier combination's is the same configuration trained again, and counts once. When no
    cell has the model (its rows leave it out), there is nothing to rank: no ranks.
    """
    truth = truth_column(yardstick)
    if (table[MODEL_ID].fillna("") == "").all():
        table = table.iloc[:0]
    if table[truth].isna().all() and not table.empty:
        raise DadynError(
            f"no cell scored its zero-shot model against the {yardstick}: the target's test "
            "recordings lack those columns; rank against the labels"
        )
    by_cell = rank_scores(table, SCORES, truth, "cell")
    ids = table[MODEL_ID].fillna("").astype(str)
    by_model = rank_scores(table[(ids == "") | ~ids.duplicated()], SCORES, truth, "cell")
    keys = [k for k in KEYS_OF_CELL if k != "seed"]
    groups = table.assign(**{MODEL_ID: ids}).groupby(keys, sort=False)
    means = groups[[*SCORES, truth]].mean().reset_index()
    same = pd.Series([_models_by_seed(group) for _, group in groups])
    means = means[(same.isna() | ~same.duplicated()).to_numpy()].copy()
    means["combination"] = ["/".join(map(str, r)) for r in means[keys].to_numpy()]
    by_combo = rank_scores(means, SCORES, truth, "combination")
    by_cell.insert(0, "over", "cells")
    by_model.insert(0, "over", "models")
    by_combo.insert(0, "over", "combinations")
    return pd.concat([by_cell, by_model, by_combo], ignore_index=True)[["over", *RANK_COLUMNS]]


def _models_by_seed(group: pd.DataFrame) -> str | None:
    """A combination's models, seed by seed; None when a cell has no model id."""
    if (group[MODEL_ID] == "").any():
        return None
    pairs = sorted(zip(group["seed"], group[MODEL_ID], strict=True))
    return ";".join(f"{seed}:{model}" for seed, model in pairs)
