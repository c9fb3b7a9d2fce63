"""Every label-free score of one run's model, from the arrays a run keeps for selection
(:func:`dadyn.experiment.selection_inputs.selection_inputs`).

Each score estimates the model's target mean squared error on one label component (vx by
default: the comparison's criterion is RMSE vx) without a target label:

- ``source_val``: the plain source validation error;
- ``iwv_<space>``: importance-weighted validation (:mod:`.iwv`), weights from a domain
  classifier (:mod:`.weights`) on the windows' ``inputs`` (each feature's mean and std over
  the window) or on the model's
  ``latents``;
- ``dev_<space>``: deep embedded validation (:mod:`.dev`), the same weights;
- ``rv_inputs`` / ``rv_latents``: reverse validation (:mod:`.reverse`), a ridge on the inputs /
  a k-NN on the latents fitted to the model's target pseudo-labels.

``ess_<space>`` is the weights' effective sample size (:func:`.weights.effective_sample_size`):
near 1 the weighted scores rest on a handful of source rows. A run without latents (no
autoencoder row) gets NaN for the latent scores.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from dadyn.selection.dev import dev_risk
from dadyn.selection.iwv import iwv_risk
from dadyn.selection.reverse import Learner, reverse_validation
from dadyn.selection.weights import effective_sample_size, importance_weights

SPACES = ("inputs", "latents")
"""Where the domain classifier and the reverse model look."""
REVERSE_LEARNER: dict[str, Learner] = {"inputs": "ridge", "latents": "knn"}
SCORES: tuple[str, ...] = (
    "source_val",
    *(f"{kind}_{space}" for kind in ("iwv", "dev", "rv") for space in SPACES),
)
"""The score columns, each an estimate of the target MSE (lower is better)."""
DIAGNOSTICS: tuple[str, ...] = tuple(f"ess_{space}" for space in SPACES)
COMPONENTS = ("vx", "vy", "wz")


def model_scores(
    arrays: Mapping[str, np.ndarray], model: str, *, seed: int = 0, component: str = "vx"
) -> dict[str, float]:
    """:data:`SCORES` and :data:`DIAGNOSTICS` of ``model``'s predictions in ``arrays``.

    Raises
    ------
    KeyError
        ``arrays`` holds no predictions of ``model``.
    """
    k = COMPONENTS.index(component)
    y = np.asarray(arrays["source_val/labels"], dtype=np.float64)[:, k]
    pred = np.asarray(arrays[f"source_val/pred/{model}"], dtype=np.float64)[:, k]
    pseudo = np.asarray(arrays[f"target_train/pred/{model}"], dtype=np.float64)[:, k]
    loss = (pred - y) ** 2
    out = {name: float("nan") for name in (*SCORES, *DIAGNOSTICS)}
    out["source_val"] = float(np.mean(loss))
    for space in SPACES:
        source, target = arrays.get(f"source_val/{space}"), arrays.get(f"target_train/{space}")
        if source is None or target is None:
            continue
        w = importance_weights(source, target, seed=seed)
        out[f"iwv_{space}"] = iwv_risk(loss, w)
        out[f"dev_{space}"] = dev_risk(loss, w)
        out[f"ess_{space}"] = effective_sample_size(w)
        out[f"rv_{space}"] = reverse_validation(
            target, pseudo, source, y, learner=REVERSE_LEARNER[space]
        )
    return out
