"""Statistics of trials: the paper's c_t, steps to the end state, tail cost.

c_t^l = min over s <= t of min over m in supp(pi*) of pi_s(m) (trial l),
c_t its mean over trials, c^T its min over trials and t (Sec. 5).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

TOLERANCE = 0.05
HOLD_CHECKPOINTS = 10  # a hit must stay within tolerance for this many checkpoints (or to the phase's end)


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


def phase_hit(
    steps: Sequence[int], probabilities: np.ndarray, target: Sequence[float], start: int, end: int,
    tolerance: float = TOLERANCE, hold: int = HOLD_CHECKPOINTS,
) -> dict[str, int | bool | None]:
    """Steps from `start` until the mixture enters the tolerance band of `target` and holds there.

    Counted only for checkpoints in [start, end] (a phase is reached before the next switch or not at
    all). The hit is the first checkpoint c with max_m |pi(m) - pi*(m)| < tolerance there and at the
    next `hold` checkpoints (fewer if the phase ends first). If the mixture is already inside the band
    at `start` nothing is credited (hit None, started_inside True): a learner that never moves must not
    'reach' a target it happened to start at.
    """
    steps_arr = np.asarray(steps)
    inside = np.abs(np.asarray(probabilities) - np.asarray(target)).max(axis=1) < tolerance
    window = np.flatnonzero((steps_arr >= start) & (steps_arr <= end))
    if window.size == 0:
        return {"hit": None, "started_inside": False}
    if inside[window[0]]:
        return {"hit": None, "started_inside": True}
    for position, index in enumerate(window):
        if inside[index] and inside[window[position:position + hold + 1]].all():
            return {"hit": int(steps_arr[index] - start), "started_inside": False}
    return {"hit": None, "started_inside": False}


def tail_mean(costs: np.ndarray, fraction: float = 0.2) -> float:
    """Mean cost over the last `fraction` of a run."""
    return float(costs[-max(1, int(len(costs) * fraction)):].mean())


def median_or_none(values: Sequence[int | None]) -> float | None:
    """Median over trials counting a trial that never got there as infinite; None if that is the median."""
    if not values:
        return None
    median = float(np.median([np.inf if v is None else v for v in values]))
    return None if np.isinf(median) else median
