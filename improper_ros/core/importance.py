"""Importance ratios of a candidate mixture against the probabilities a mixer logged.

The mixer logs, every tick t, the probabilities pi_log,t it sampled with and the index m_t it drew, so
rho_t = pi_c,t(m_t) / pi_log,t(m_t) is exact: no behaviour policy has to be fitted. When some
controllers were stale the mixer sampled among the fresh ones only and logged those renormalised
probabilities (zero for the stale ones); the candidate, run by the same mixer, would have done the
same, so pi_c is renormalised over the controllers with pi_log,t > 0 on that tick.
"""

from __future__ import annotations

import numpy as np


def importance_ratios(probabilities: np.ndarray, selected: np.ndarray, candidate: np.ndarray) -> np.ndarray:
    """rho_t = pi_c,t(m_t) / pi_log,t(m_t), with pi_c renormalised over the controllers fresh at t.

    `candidate` is one mixture (M) or one per tick (T x M). A tick where the candidate puts no mass
    on any fresh controller has ratio 0: the candidate mixer would have had nothing to forward.
    """
    fresh = probabilities > 0.0
    restricted = np.where(fresh, candidate, 0.0)
    totals = restricted.sum(axis=1)
    rows = np.arange(len(selected))
    candidate_chosen = np.divide(
        restricted[rows, selected], totals, out=np.zeros(len(selected)), where=totals > 0.0
    )
    return candidate_chosen / probabilities[rows, selected]
