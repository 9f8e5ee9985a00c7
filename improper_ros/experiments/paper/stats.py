"""Statistics of trials: the paper's c_t and the tail cost (convergence: evaluate.convergence).

c_t^l = min over s <= t of min over m in supp(pi*) of pi_s(m) (trial l),
c_t its mean over trials, c^T its min over trials and t (Sec. 5).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def c_t_per_trial(probabilities: np.ndarray, support: Sequence[int]) -> np.ndarray:
    """trials x checkpoints array of c_t^l from trials x checkpoints x M probabilities."""
    watched = probabilities[:, :, list(support)].min(axis=2)
    return np.minimum.accumulate(watched, axis=1)


def c_t_summary(probabilities: np.ndarray, support: Sequence[int]) -> tuple[np.ndarray, float]:
    """(c_t, c^T)."""
    per_trial = c_t_per_trial(probabilities, support)
    return per_trial.mean(axis=0), float(per_trial.min())


def tail_mean(costs: np.ndarray, fraction: float = 0.2) -> float:
    """Mean cost over the last `fraction` of a run."""
    return float(costs[-max(1, int(len(costs) * fraction)):].mean())
