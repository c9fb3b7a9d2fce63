"""Statistics of two robots' latent sets shared by the aligners, the reports and ``compare``."""

from __future__ import annotations

import numpy as np


def domain_accuracy(z_source: np.ndarray, z_target: np.ndarray, *, seed: int) -> float:
    """Balanced accuracy of a logistic-regression domain classifier (standardised latents,
    2-fold stratified cross-validation): 0.5 when the robots cannot be told apart."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import StratifiedKFold, cross_val_score
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    z = np.concatenate([z_source, z_target])
    y = np.concatenate([np.ones(len(z_source)), np.zeros(len(z_target))])
    clf = make_pipeline(StandardScaler(), LogisticRegression(max_iter=1000))
    folds = StratifiedKFold(n_splits=2, shuffle=True, random_state=seed)
    return float(cross_val_score(clf, z, y, cv=folds, scoring="balanced_accuracy").mean())
