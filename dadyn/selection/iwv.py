"""Importance-weighted validation (IWV; Sugiyama, Krauledat and Müller 2007, "Covariate shift
adaptation by importance weighted cross validation", JMLR 8): the target risk of a model,
estimated on labelled source validation rows as the mean of each row's loss × its density
ratio w(x) = p_target(x) / p_source(x). Unbiased under covariate shift (p(y | x) shared) with the
true ratio: E_s[w ℓ] = E_t[ℓ]."""

from __future__ import annotations

import numpy as np


def _pair(losses: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    loss = np.asarray(losses, dtype=np.float64).ravel()
    w = np.asarray(weights, dtype=np.float64).ravel()
    if len(loss) != len(w) or len(loss) == 0:
        raise ValueError(
            f"need one weight per loss and at least one row, got {len(loss)} losses and "
            f"{len(w)} weights"
        )
    return loss, w


def iwv_risk(losses: np.ndarray, weights: np.ndarray) -> float:
    """(1/n) Σ w_i ℓ_i over the source validation rows."""
    loss, w = _pair(losses, weights)
    return float(np.mean(w * loss))
