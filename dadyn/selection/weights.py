"""Importance weights p_target(x) / p_source(x) from a domain classifier (Sugiyama et al. 2007;
Bickel et al. 2009): a logistic regression told source rows (0) from target rows (1).

By Bayes' rule the classifier's odds P(t | x) / P(s | x) are the density ratio times the class
prior n_t / n_s, so w(x) = exp(logit(x)) · n_s / n_t. Each source row's weight comes from a
classifier fitted without it (stratified k-fold cross-fitting), so a flexible classifier cannot
reward the very rows it memorised.
"""

from __future__ import annotations

import numpy as np
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import StratifiedKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

N_SPLITS = 5
"""Cross-fitting folds."""
MAX_LOGIT = 30.0
"""Logits are clipped to ± this before exponentiation (weights within e^±30)."""


def _check(source: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    xs = np.asarray(source, dtype=np.float64)
    xt = np.asarray(target, dtype=np.float64)
    xs, xt = (x.reshape(len(x), -1) for x in (xs, xt))
    if xs.shape[1] != xt.shape[1]:
        raise ValueError(
            f"source and target features differ in width: {xs.shape[1]} and {xt.shape[1]}"
        )
    if len(xs) < N_SPLITS or len(xt) < N_SPLITS:
        raise ValueError(
            f"importance weights need at least {N_SPLITS} rows per domain, got "
            f"{len(xs)} source and {len(xt)} target"
        )
    return xs, xt


def importance_weights(
    source: np.ndarray, target: np.ndarray, *, seed: int = 0, c: float = 1.0
) -> np.ndarray:
    """The density ratio p_target / p_source at each ``source`` row, estimated by a
    standardised, L2-regularised (inverse strength ``c``) logistic regression, cross-fitted
    over :data:`N_SPLITS` stratified folds shuffled by ``seed``.

    Parameters
    ----------
    source, target
        Features (rows × any shape, flattened per row) of the two domains.

    Returns
    -------
    numpy.ndarray
        One weight per source row; their mean is ≈ 1 when the classifier is calibrated.
    """
    xs, xt = _check(source, target)
    x = np.concatenate([xs, xt])
    d = np.concatenate([np.zeros(len(xs), int), np.ones(len(xt), int)])
    weights = np.empty(len(xs))
    folds = StratifiedKFold(N_SPLITS, shuffle=True, random_state=seed)
    for train, test in folds.split(x, d):
        clf = make_pipeline(StandardScaler(), LogisticRegression(C=c, max_iter=2000))
        clf.fit(x[train], d[train])
        at = test[d[test] == 0]
        prior = np.sum(d[train] == 0) / np.sum(d[train] == 1)
        logit = np.clip(clf.decision_function(x[at]), -MAX_LOGIT, MAX_LOGIT)
        weights[at] = np.exp(logit) * prior
    return weights


def effective_sample_size(weights: np.ndarray) -> float:
    """Kish's effective sample size (Σw)² / Σw²: the number of equally weighted rows that
    estimate as precisely; the row count for equal weights, near 1 when one row dominates."""
    w = np.asarray(weights, dtype=np.float64)
    return float(w.sum() ** 2 / np.sum(w**2))
