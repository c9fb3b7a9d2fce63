"""Label-free model selection: scores of a domain-adapted model that read no target label,
one module per idea.

- :mod:`.weights`: density ratios p_target / p_source from a cross-fitted domain classifier;
- :mod:`.iwv`: importance-weighted validation (Sugiyama et al. 2007);
- :mod:`.dev`: deep embedded validation, IWV with a control variate (You et al. 2019);
- :mod:`.reverse`: reverse validation (Zhong et al. 2010);
- :mod:`.scores`: every score of one run's model; :mod:`.rank`: Spearman's ρ against the true
  error over a grid, and each score's pick.
"""

from dadyn.selection.dev import control_variate, dev_risk
from dadyn.selection.iwv import iwv_risk
from dadyn.selection.rank import RANK_COLUMNS, rank_scores, spearman
from dadyn.selection.reverse import LEARNERS, reverse_predictions, reverse_validation
from dadyn.selection.scores import DIAGNOSTICS, SCORES, SPACES, model_scores
from dadyn.selection.weights import effective_sample_size, importance_weights

__all__ = [
    "DIAGNOSTICS",
    "LEARNERS",
    "RANK_COLUMNS",
    "SCORES",
    "SPACES",
    "control_variate",
    "dev_risk",
    "effective_sample_size",
    "importance_weights",
    "iwv_risk",
    "model_scores",
    "rank_scores",
    "reverse_predictions",
    "reverse_validation",
    "spearman",
]
