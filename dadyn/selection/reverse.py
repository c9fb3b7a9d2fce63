"""Reverse validation (Zhong, Fan, Yang, Verscheure and Ren 2010, "Cross validation framework to
choose amongst models and datasets for transfer learning", ECML PKDD): label the target's
unlabelled rows with the model (pseudo-labels), train a reverse model on those pseudo-labels
alone, and score the reverse model on the labelled source validation rows. A model whose
target predictions are consistent with the source's labels transfers back with a low error.

The paper retrains the whole transfer algorithm in reverse; here the reverse model is a cheap
learner on fixed features (:data:`LEARNERS`): ridge regression (α by leave-one-out over
:data:`ALPHAS`), or k-nearest neighbours, which on the model's own latents is not a mere copy
of a linear forward probe (a ridge fit to a linear probe's outputs on the same latents would
reproduce the probe, and the score would be the source validation error).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from sklearn.linear_model import RidgeCV
from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

Learner = Literal["ridge", "knn"]
LEARNERS: tuple[Learner, ...] = ("ridge", "knn")
ALPHAS = tuple(float(a) for a in np.logspace(-3, 3, 13))
"""The reverse ridge's candidate penalties."""
K_NEIGHBOURS = 10
"""The reverse k-NN's neighbours (fewer when the target has fewer rows)."""


def _rows(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    return x.reshape(len(x), -1)


def reverse_predictions(
    target_x: np.ndarray, pseudo: np.ndarray, val_x: np.ndarray, *, learner: Learner = "ridge"
) -> np.ndarray:
    """The reverse model's predictions at ``val_x``, fitted on (``target_x``, ``pseudo``)
    with features standardised on the target rows."""
    xt, xv = _rows(target_x), _rows(val_x)
    yt = np.asarray(pseudo, dtype=np.float64)
    if len(xt) != len(yt) or len(xt) == 0:
        raise ValueError(
            f"need one pseudo-label per target row and at least one row, got {len(xt)} rows "
            f"and {len(yt)} pseudo-labels"
        )
    if learner == "ridge":
        model = make_pipeline(StandardScaler(), RidgeCV(alphas=ALPHAS))
    elif learner == "knn":
        model = make_pipeline(
            StandardScaler(), KNeighborsRegressor(n_neighbors=min(K_NEIGHBOURS, len(xt)))
        )
    else:
        raise ValueError(f"unknown reverse learner {learner!r}; choose from: {', '.join(LEARNERS)}")
    return np.asarray(model.fit(xt, yt).predict(xv)).reshape((len(xv), *yt.shape[1:]))


def reverse_validation(
    target_x: np.ndarray,
    pseudo: np.ndarray,
    val_x: np.ndarray,
    val_y: np.ndarray,
    *,
    learner: Learner = "ridge",
) -> float:
    """Mean squared error of the reverse model on the source validation rows (over every
    entry of ``val_y``)."""
    pred = reverse_predictions(target_x, pseudo, val_x, learner=learner)
    return float(np.mean((pred - np.asarray(val_y, dtype=np.float64).reshape(pred.shape)) ** 2))
