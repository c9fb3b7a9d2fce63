"""Deep embedded validation (DEV; You, Wang, Cao, Long and Wang 2019, "Towards accurate model
selection in deep unsupervised domain adaptation", ICML): IWV with a control variate.

The weights themselves have a known mean, E_s[w] = 1, so with the weighted losses L = w ⊙ ℓ the
estimate mean(L) + η (mean(w) − 1) is unbiased for any η, and its variance is smallest at
η = −Cov(L, w) / Var(w) (both estimated on the same rows, as in the paper's Algorithm 1).
"""

from __future__ import annotations

import numpy as np

from dadyn.selection.iwv import _pair


def control_variate(losses: np.ndarray, weights: np.ndarray) -> float:
    """η = −Cov(w ⊙ ℓ, w) / Var(w) (sample moments, ddof = 1); 0 when the weights do not
    vary (nothing to correct) or with fewer than 2 rows."""
    loss, w = _pair(losses, weights)
    if len(w) < 2:
        return 0.0
    var = float(np.var(w, ddof=1))
    if var <= 1e-12 * max(1.0, float(np.mean(w)) ** 2):
        return 0.0
    return -float(np.cov(w * loss, w, ddof=1)[0, 1]) / var


def dev_risk(losses: np.ndarray, weights: np.ndarray) -> float:
    """mean(w ⊙ ℓ) + η mean(w) − η with η of :func:`control_variate`: IWV when the weights
    are all equal."""
    loss, w = _pair(losses, weights)
    eta = control_variate(loss, w)
    return float(np.mean(w * loss) + eta * np.mean(w) - eta)
