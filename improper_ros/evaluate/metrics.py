"""Metrics of a mixer run, as pure functions of arrays (no bag, no plotting).

``c_t`` follows the paper (Zaki et al., ICML 2022): the convergence rate of
ACIL degrades with ``c_t``, the smallest probability the learner has put, up to
tick t, on any controller the optimal mixture uses. Offline the optimal
mixture is unknown, so the final mixture stands in for it: the controllers
with final probability above ``support_threshold`` (default 0.01).
"""

from __future__ import annotations

import numpy as np

SUPPORT_THRESHOLD = 0.01
BACKLOG_TAIL = 0.2  # mean backlog over the last 20% of state messages
UPRIGHT_ANGLE = 0.2095  # rad, 12 degrees: the usual "pole has fallen" threshold


def usage(selected: np.ndarray, count: int) -> np.ndarray:
    """Fraction of ticks on which each of ``count`` controllers was selected."""
    if len(selected) == 0:
        return np.zeros(count)
    return np.bincount(selected, minlength=count)[:count] / len(selected)


def discounted_return(rewards: np.ndarray, gamma: float) -> float:
    """sum_t gamma^t r_t from the first reward in the bag."""
    if len(rewards) == 0:
        return 0.0
    return float(np.sum(rewards * gamma ** np.arange(len(rewards))))


def support(final_probabilities: np.ndarray, threshold: float = SUPPORT_THRESHOLD) -> np.ndarray:
    """Indices of the controllers the final mixture uses."""
    return np.flatnonzero(final_probabilities > threshold)


def c_t(probabilities: np.ndarray, threshold: float = SUPPORT_THRESHOLD) -> np.ndarray:
    """Running minimum over ticks of min_{i in support} p_t(i); NaN rows are skipped."""
    if probabilities.size == 0:
        return np.zeros(0)
    used = support(probabilities[-1], threshold)
    per_tick = np.nanmin(probabilities[:, used], axis=1) if len(used) else np.ones(len(probabilities))
    per_tick = np.where(np.isnan(per_tick), np.inf, per_tick)
    return np.minimum.accumulate(per_tick)


def mean_backlog(queue_lengths: np.ndarray, tail: float = BACKLOG_TAIL) -> float | None:
    """Mean total queue length over the last ``tail`` fraction of state messages."""
    if len(queue_lengths) == 0:
        return None
    start = min(int(len(queue_lengths) * (1 - tail)), len(queue_lengths) - 1)
    return float(np.nanmean(np.nansum(queue_lengths[start:], axis=1)))


def upright_fraction(pole_angles: np.ndarray, limit: float = UPRIGHT_ANGLE) -> float | None:
    """Fraction of state messages with |theta| below ``limit``."""
    if len(pole_angles) == 0:
        return None
    return float(np.mean(np.abs(pole_angles) < limit))


def diagnostic_counts(diagnostics: list[dict[str, str]]) -> dict[str, float]:
    """Largest value reported for each key mentioning 'stale' or 'rejected'.

    The mixer's diagnostics carry cumulative counters, so the largest value is
    the run's total; a key that never holds a number is ignored.
    """
    counts: dict[str, float] = {}
    for entry in diagnostics:
        for key, value in entry.items():
            if key in ("name", "message") or not any(w in key.lower() for w in ("stale", "rejected")):
                continue
            try:
                number = float(value)
            except ValueError:
                continue
            counts[key] = max(counts.get(key, number), number)
    return counts
