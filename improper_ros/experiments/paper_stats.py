"""Statistics of trials: the paper's c_t, steps to the end state, tail cost.

c_t^l = min over s <= t of min over m in supp(pi*) of pi_s(m) (trial l),
c_t its mean over trials, c^T its min over trials and t (Sec. 5).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

TOLERANCE = 0.05


def c_t_per_trial(probabilities: np.ndarray, support: Sequence[int]) -> np.ndarray:
    """trials x checkpoints array of c_t^l from trials x checkpoints x M probabilities."""
    watched = probabilities[:, :, list(support)].min(axis=2)
    return np.minimum.accumulate(watched, axis=1)


def c_t_summary(probabilities: np.ndarray, support: Sequence[int]) -> tuple[np.ndarray, float]:
    """(c_t, c^T)."""
    per_trial = c_t_per_trial(probabilities, support)
    return per_trial.mean(axis=0), float(per_trial.min())


def steps_to_target(
    steps: Sequence[int], probabilities: np.ndarray, target: Sequence[float], after: int = 0,
    tolerance: float = TOLERANCE,
) -> int | None:
    """Steps after `after` until max_m |pi(m) - pi*(m)| < tolerance first holds (None: never)."""
    gap = np.abs(np.asarray(probabilities) - np.asarray(target)).max(axis=1)
    for step, g in zip(steps, gap, strict=True):
        if step >= after and g < tolerance:
            return int(step - after)
    return None


def tail_mean(costs: np.ndarray, fraction: float = 0.2) -> float:
    """Mean cost over the last `fraction` of a run."""
    return float(costs[-max(1, int(len(costs) * fraction)):].mean())


def median_or_none(values: Sequence[int | None]) -> float | None:
    """Median over trials counting a trial that never got there as infinite; None if that is the median."""
    if not values:
        return None
    median = float(np.median([np.inf if v is None else v for v in values]))
    return None if np.isinf(median) else median
