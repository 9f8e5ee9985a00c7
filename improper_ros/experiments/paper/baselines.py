"""Baselines on a case's environment and seeds: single controllers, the best
fixed mixture on a grid, EXP3 (bandit feedback), ACIL AC and NAC (defaults).

Score: queues, mean backlog over the last 20% of a continuing run (lower is
better); chain, the exact V(s_1) of the final mixture (higher is better).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from improper_ros.envs import chain_mdp
from improper_ros.experiments.paper import trial_tasks
from improper_ros.experiments.paper.cases import PaperCase
from improper_ros.experiments.paper.stats import tail_mean
from improper_ros.experiments.trials.tasks import Task

CHAIN_DISCOUNT = chain_mdp.DISCOUNT


def score_trial(case: PaperCase, trial: Any) -> float:
    if case.env == "chain":
        return chain_mdp.exact_value(trial.probabilities[-1], CHAIN_DISCOUNT)
    return tail_mean(trial.costs)


def _fixed(probs: list[float]) -> str:
    return "fixed:" + ",".join(str(p) for p in probs)


def mixture_grid(m: int, points: int) -> list[list[float]]:
    """Two controllers: p on a grid; more: the corners and the uniform mixture."""
    if m == 2:
        return [[float(p), float(1 - p)] for p in np.linspace(0.0, 1.0, points)]
    corners = [list(np.eye(m)[i]) for i in range(m)]
    return [*corners, [1.0 / m] * m]


def _mixtures(case: PaperCase, grid: int) -> list[list[float]]:
    """Each controller alone, then the grid (the chain's values are exact: no trials)."""
    m = len(case.controllers)
    return [list(np.eye(m)[i]) for i in range(m)] + mixture_grid(m, grid)


def baseline_tasks(case: PaperCase, steps: int, seeds: list[int], grid: int) -> list[Task]:
    """The trials the baselines need: every fixed mixture on every seed (queues), then EXP3 and AC."""
    found = [] if case.env == "chain" else [
        trial_tasks.trial(case, _fixed(probs), "default", steps, s) for probs in _mixtures(case, grid) for s in seeds]
    return found + [trial_tasks.trial(case, algorithm, "default", steps, s)
                    for algorithm in ("exp3", "ac") for s in seeds]


def baselines_from(case: PaperCase, seeds: list[int], grid: int, trials: list[Any],
                   learner_scores: dict[str, list[float]]) -> dict[str, Any]:
    """The baselines from the trials of baseline_tasks (same order) and the learners' own scores."""
    better = max if case.env == "chain" else min
    mixtures = _mixtures(case, grid)
    if case.env == "chain":
        scores = [chain_mdp.exact_value(probs, CHAIN_DISCOUNT) for probs in mixtures]
    else:
        scores = [float(np.mean([tail_mean(t.costs) for t in trials[k * len(seeds):(k + 1) * len(seeds)]]))
                  for k in range(len(mixtures))]
        trials = trials[len(mixtures) * len(seeds):]
    m = len(case.controllers)
    singles = {name: scores[i] for i, name in enumerate(case.controllers)}
    best_single = better(singles, key=singles.get)
    best_probs, best_score = better(list(zip(mixtures[m:], scores[m:], strict=True)), key=lambda x: x[1])
    learners = dict(learner_scores)
    for k, algorithm in enumerate(("exp3", "ac")):
        learners[algorithm] = [score_trial(case, t) for t in trials[k * len(seeds):(k + 1) * len(seeds)]]
    return {
        "score": "V(s_1), higher is better" if case.env == "chain" else "tail mean backlog, lower is better",
        "singles": singles, "best_single": [best_single, singles[best_single]],
        "best_fixed": [best_probs, best_score],
        "learners": {k: float(np.mean(v)) for k, v in learners.items()},
        "learners_std": {k: float(np.std(v)) for k, v in learners.items()},
    }
