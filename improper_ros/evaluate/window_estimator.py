"""The steady-state value of a candidate mixture from logged ticks: importance weights over a sliding window.

For a continuing system (queues, a robot on a course) what matters is the mean reward per tick in
steady state. The reward r_t depends on the state, which the last decisions made; so r_t is
re-weighted by the importance ratios of the K decisions up to it,

    W_t = prod_{k = t-K+1}^{t} rho_k,   rho_k = pi_c(m_k | s_k) / pi_used,k(m_k)   (core/importance.py),

and the candidate's value is the weighted mean V_K = sum_t W_t r_t / sum_t W_t (self-normalised:
weighted importance sampling). Every tick from the K-th of each run on is used (windows overlap;
none crosses from one run to the next). The estimand is the reward after K of the candidate's
decisions taken from states the log visited: the steady-state value when K is long against the
time the system takes to forget its state (the report shows the rewards' autocorrelation time
beside K), biased towards the log's states when it is not.

Effective sample size: (sum W)^2 / sum W^2 over disjoint windows (every K-th), so it counts
independent-ish windows, as many as the log has when the candidate is the logging mixture, and
collapses as exp(-K KL)-like when it is not: with K decisions per window, a candidate far from the
log gives almost all the weight to a handful of windows. Intervals are percentile bootstraps over
blocks of K consecutive windows (seeded), which keeps the windows' overlap inside a block.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from improper_ros.core.importance import importance_ratios

DEFAULT_HORIZON = 200
DEFAULT_LEVEL = 0.95
DEFAULT_BOOTSTRAP = 1000


@dataclass
class WindowEstimate:
    candidate: list[float]
    horizon: int
    value: float  # V_K, mean reward per tick
    interval: tuple[float, float]
    ess: float  # of `windows` disjoint windows
    windows: int

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Run:
    """One run's ticks: the probabilities drawn from (T x M), the draws (T) and the rewards (T)."""

    probabilities: np.ndarray
    selected: np.ndarray
    rewards: np.ndarray


def window_weights(run: Run, candidate: np.ndarray, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """(W_t, r_t) for t = K-1 .. T-1 of one run (empty if it is shorter than K)."""
    ratios = importance_ratios(run.probabilities, run.selected, candidate)
    if len(ratios) < horizon:
        return np.zeros(0), np.zeros(0)
    with np.errstate(divide="ignore"):
        logs = np.log(ratios)  # -inf where the candidate would not have drawn m_t: weight 0
    zero = np.concatenate([[0], np.cumsum(ratios == 0.0)])
    finite = np.where(np.isfinite(logs), logs, 0.0)
    cumulative = np.concatenate([[0.0], np.cumsum(finite)])
    ends = np.arange(horizon, len(ratios) + 1)
    log_weights = cumulative[ends] - cumulative[ends - horizon]
    weights = np.where(zero[ends] - zero[ends - horizon] > 0, 0.0, np.exp(log_weights))
    return weights, run.rewards[horizon - 1:]


def ess(weights: np.ndarray) -> float:
    squares = float(np.sum(weights**2))
    return float(np.sum(weights) ** 2 / squares) if squares > 0.0 else 0.0


def estimate_window(runs: Sequence[Run], candidate: Sequence[float], horizon: int = DEFAULT_HORIZON,
                    level: float = DEFAULT_LEVEL, bootstrap: int = DEFAULT_BOOTSTRAP, seed: int = 0) -> WindowEstimate:
    """V_K of `candidate` (M probabilities) from the runs, its interval and effective sample size."""
    if horizon < 1 or not 0.0 < level < 1.0 or bootstrap < 1:
        raise ValueError("need horizon >= 1, level in (0, 1) and bootstrap >= 1")
    pi_c = np.asarray(candidate, dtype=float)
    weighted_sums, weight_sums, disjoint = [], [], []
    for run in runs:
        weights, rewards = window_weights(run, pi_c, horizon)
        if not len(weights):
            continue
        disjoint.append(weights[::horizon])
        blocks = np.arange(len(weights)) // horizon
        weighted_sums.append(np.bincount(blocks, weights=weights * rewards))
        weight_sums.append(np.bincount(blocks, weights=weights))
    nan = (float("nan"), float("nan"))
    if not weight_sums:
        return WindowEstimate(pi_c.tolist(), horizon, float("nan"), nan, 0.0, 0)
    numerators, denominators = np.concatenate(weighted_sums), np.concatenate(weight_sums)
    windows = np.concatenate(disjoint)
    total = float(denominators.sum())
    value = float(numerators.sum() / total) if total > 0.0 else float("nan")
    counts = np.random.default_rng(seed).multinomial(len(numerators), np.full(len(numerators), 1.0 / len(numerators)),
                                                     size=bootstrap)
    with np.errstate(invalid="ignore", divide="ignore"):
        draws = (counts @ numerators) / (counts @ denominators)
    draws = draws[np.isfinite(draws)]
    tails = 100 * np.array([(1 - level) / 2, (1 + level) / 2])
    interval = tuple(float(x) for x in np.percentile(draws, tails)) if len(draws) else nan
    return WindowEstimate(pi_c.tolist(), horizon, value, interval, ess(windows), len(windows))
