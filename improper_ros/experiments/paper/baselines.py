"""Baselines on a case's environment and seeds: single controllers, the best
fixed mixture on a grid, EXP3 (bandit feedback), ACIL AC and NAC (defaults).

Score: queues, mean backlog over the last 20% of a continuing run (lower is
better); chain, the exact V(s_1) of the final mixture (higher is better).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from improper_ros.envs import chain_mdp
from improper_ros.experiments.paper.cases import PaperCase
from improper_ros.experiments.paper.runner import run_trial
from improper_ros.experiments.paper.stats import tail_mean

CHAIN_DISCOUNT = 0.9


def score_trial(case: PaperCase, trial: Any) -> float:
    if case.env == "chain":
        return chain_mdp.exact_value(trial.probabilities[-1], CHAIN_DISCOUNT)
    return tail_mean(trial.costs)


def score_mixture(case: PaperCase, probs: list[float], steps: int, seeds: list[int]) -> float:
    if case.env == "chain":
        return chain_mdp.exact_value(probs, CHAIN_DISCOUNT)
    spec = "fixed:" + ",".join(str(p) for p in probs)
    return float(np.mean([tail_mean(run_trial(case, spec, "default", steps, s).costs) for s in seeds]))


def mixture_grid(m: int, points: int) -> list[list[float]]:
    """Two controllers: p on a grid; more: the corners and the uniform mixture."""
    if m == 2:
        return [[float(p), float(1 - p)] for p in np.linspace(0.0, 1.0, points)]
    corners = [list(np.eye(m)[i]) for i in range(m)]
    return [*corners, [1.0 / m] * m]


def run_baselines(case: PaperCase, steps: int, seeds: list[int], grid: int,
                  learner_scores: dict[str, list[float]] | None = None) -> dict[str, Any]:
    better = max if case.env == "chain" else min
    m = len(case.controllers)
    singles = {name: score_mixture(case, list(np.eye(m)[i]), steps, seeds) for i, name in enumerate(case.controllers)}
    best_single = better(singles, key=singles.get)
    mixtures = [(probs, score_mixture(case, probs, steps, seeds)) for probs in mixture_grid(m, grid)]
    best_probs, best_score = better(mixtures, key=lambda x: x[1])
    learners = dict(learner_scores or {})
    for algorithm in ("exp3", "nac", "ac"):
        if algorithm not in learners:
            learners[algorithm] = [score_trial(case, run_trial(case, algorithm, "default", steps, s))
                                   for s in seeds]
    return {
        "score": "V(s_1), higher is better" if case.env == "chain" else "tail mean backlog, lower is better",
        "singles": singles, "best_single": [best_single, singles[best_single]],
        "best_fixed": [best_probs, best_score],
        "learners": {k: float(np.mean(v)) for k, v in learners.items()},
        "learners_std": {k: float(np.std(v)) for k, v in learners.items()},
    }
