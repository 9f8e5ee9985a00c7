"""Contextual NAC learns what no stationary mixture of the same two controllers can: serve where the packets are.

Two queues at (0.4, 0.4), {serve:0, serve:1}, from pi(serve0) = 0.8 in every state, 15,000 slots, seeds
0-2 (the same arrivals for every policy of a seed); the tail backlog is the mean over the last fifth.
Measured (2026-12-18): contextual NAC median 1.83 (seeds 1.80, 1.87, 1.83), the best stationary
mixture pi(serve0) = 0.5 median 4.87, LQF median 1.66, the start pi(serve0) = 0.8 held fixed 1000 (the
buffer: queue 1 is served below its rate); the contextual / stationary ratio 0.37.
The bounds are about twice those: ratio below 0.75, contextual median below 3.6.
"""

from __future__ import annotations

import numpy as np

from improper_ros.experiments.contextual.bench import (
    QUEUE_POLICY,
    TWO,
    _contextual,
    _fixed,
    _queue_run,
    start_theta,
)
from improper_ros.experiments.paper.stats import tail_mean

STEPS, SEEDS = 15_000, range(3)


def test_contextual_nac_reaches_lqf_territory_from_a_stationary_start() -> None:
    settings = {**QUEUE_POLICY, "theta_init": start_theta(0.8)}
    contextual, stationary, starts = [], [], []
    for seed in SEEDS:
        costs, learner = _queue_run((0.4, 0.4), TWO, _contextual(settings), STEPS, seed)
        contextual.append(tail_mean(costs))
        stationary.append(tail_mean(_queue_run((0.4, 0.4), TWO, _fixed([0.5, 0.5]), STEPS, seed)[0]))
        starts.append(tail_mean(_queue_run((0.4, 0.4), TWO, _fixed([0.8, 0.2]), STEPS, seed)[0]))
        # what it learned: serve queue 0 when only it has packets, queue 1 when only that one has
        assert learner.probabilities(np.array([6.0, 0.0]))[0] > 0.9
        assert learner.probabilities(np.array([0.0, 6.0]))[0] < 0.1
    ratio = np.median(contextual) / np.median(stationary)
    assert np.median(starts) > np.median(stationary)  # the start is no better than the best stationary point
    assert ratio < 0.75, (contextual, stationary)
    assert np.median(contextual) < 3.6, contextual
