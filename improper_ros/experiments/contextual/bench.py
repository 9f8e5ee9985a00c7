"""Contextual mixtures pi_Theta(m | s) = softmax(Theta f(s)) against the best stationary ones, in-process.

The paper's Discussion ends with mixtures that "look at the current state and mix accordingly";
these are the measurements behind BENCHMARKS.md's section on them (bench/contextual.py), each
through rollout.run_rollout with the package's queue and chain environments:

- two queues {serve:0, serve:1}: contextual NAC (the robust variant, policy_features bias_state,
  f = [1, q / 5]) against LQF (serve the longer queue: a state-dependent choice between the same two
  controllers) and the best stationary mixture (a grid of fixed pi(serve0), the best point measured
  on all seeds). The tail backlog is the mean backlog of the run's last fifth (stats.tail_mean).
- the 4-queue path graph with the paper's five controllers at rates 0.495 (MER ties by MaxWeight):
  the contextual mixture's mean delay against MER's, the best stationary mixture (the paper's
  delay table, SPGE's target), by Little's law (tail backlog / total arrival rate).
- the chain MDP: V(s_1) of the learned contextual policy (exact, from its P(forward | s_j)) against
  the (0.5, 0.5) mixture, the best stationary one.

The same seed gives every policy the same arrivals (QueueNetwork draws them apart from the schedule).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from improper_ros.core.acil_addons import ADDON_NAMES
from improper_ros.core.baselines import FixedMixture
from improper_ros.core.learner import Learner
from improper_ros.core.learners import make_learner
from improper_ros.core.rollout import UniformStream, run_rollout
from improper_ros.envs import chain_mdp
from improper_ros.envs.controlled import ChainEnv, QueueEnv
from improper_ros.envs.queues import PATH4_SCHEDULES, QueueNetworkConfig
from improper_ros.evaluate.convergence import LATE
from improper_ros.experiments.paper.baselines import CHAIN_DISCOUNT
from improper_ros.experiments.paper.cases import PATH4_CONTROLLERS
from improper_ros.experiments.paper.stats import tail_mean

TWO = ("serve:0", "serve:1")
QUEUE_POLICY = {"policy_features": "bias_state", "policy_feature_scale": 5.0}
PATH_POLICY = {"policy_features": "bias_state", "policy_feature_scale": 10.0}
CHAIN_SETTINGS = {"policy_features": "bias_state", "features": "identity",
                  "robust_addons": [a for a in ADDON_NAMES if a != "quadratic"]}  # as the nac_chain case
PATH_RATES = (0.495,) * 4
STATIONARY_GRID = tuple(round(0.05 * i, 2) for i in range(1, 20))  # fixed pi(serve0)
WINDOW = 5_000  # steps per window of the steps-to-target rule

Progress = Callable[[int], None] | None


def start_theta(p_first: float) -> list[float]:
    """theta_init (the bias column of Theta) of pi(serve0) = p_first in every state."""
    return [math.log(p_first), math.log(1.0 - p_first)]


def steps_to_hold(costs: np.ndarray, target: float, window: int = WINDOW) -> int | None:
    """Steps until the mean backlog of every later window of `window` steps is at most `target`.

    The end of the first window of the held suffix; None when it never holds, or holds only from the
    run's last tenth (evaluate.convergence.LATE: too short a hold to tell).
    """
    windows = costs[: len(costs) // window * window].reshape(-1, window).mean(axis=1)
    held = np.logical_and.accumulate((windows <= target)[::-1])[::-1]
    if not held.any():
        return None
    end = (int(np.argmax(held)) + 1) * window
    return end if end <= (1.0 - LATE) * len(costs) else None


def _queue_run(rates: Sequence[float], controllers: Sequence[str], learner: Callable[[int, int], Learner],
               steps: int, seed: int, schedules=None, tie_break: str = "random",
               progress: Progress = None) -> tuple[np.ndarray, Learner]:
    network = QueueNetworkConfig(rates=tuple(rates)) if schedules is None else \
        QueueNetworkConfig(rates=tuple(rates), schedules=schedules)
    env = QueueEnv(network, controllers, seed, tie_break)
    built = learner(len(controllers), env.state_dim)
    run = run_rollout(env, built, UniformStream(seed + 7), steps=steps, restarts=np.random.default_rng(seed + 13),
                      record_every=max(1, steps // 100), progress=progress)
    return run.costs, built


def _fixed(probs: Sequence[float]) -> Callable[[int, int], Learner]:
    return lambda m, d: FixedMixture(list(probs), m)


def _contextual(settings: dict[str, Any]) -> Callable[[int, int], Learner]:
    return lambda m, d: make_learner("nac", m, d, settings)


def two_queue(rates: tuple[float, float], p_start: float, seeds: int, steps: int, target: float | None = None,
              target_lqf_ratio: float | None = None, grid_seeds: int = 2, progress: Progress = None) -> dict[str, Any]:
    """Contextual NAC from pi(serve0) = p_start, LQF and the best stationary mixture, tail backlogs per seed."""
    lqf = [tail_mean(_queue_run(rates, ("lqf",), _fixed([1.0]), steps, seed, progress=progress)[0])
           for seed in range(seeds)]
    grid = {p: float(np.mean([tail_mean(_queue_run(rates, TWO, _fixed([p, 1 - p]), steps, seed,
                                                   progress=progress)[0]) for seed in range(grid_seeds)]))
            for p in STATIONARY_GRID}
    best_p = min(grid, key=grid.get)
    stationary = [tail_mean(_queue_run(rates, TWO, _fixed([best_p, 1 - best_p]), steps, seed, progress=progress)[0])
                  for seed in range(seeds)]
    goal = target if target is not None else float(target_lqf_ratio * np.median(lqf))
    settings = {**QUEUE_POLICY, "theta_init": start_theta(p_start)}
    contextual, steps_taken, heatmaps = [], [], []
    for seed in range(seeds):
        costs, learner = _queue_run(rates, TWO, _contextual(settings), steps, seed, progress=progress)
        contextual.append(tail_mean(costs))
        steps_taken.append(steps_to_hold(costs, goal))
        heatmaps.append(serve0_map(learner))
    return {
        "rates": list(rates), "controllers": list(TWO), "p_start": p_start, "seeds": seeds, "steps": steps,
        "policy": settings, "target": goal, "target_lqf_ratio": target_lqf_ratio,
        "lqf": lqf, "stationary_grid": {str(p): v for p, v in grid.items()}, "grid_seeds": grid_seeds,
        "best_stationary_p": best_p, "stationary": stationary, "contextual": contextual,
        "steps_to_target": steps_taken, "serve0_map_seed0": heatmaps[0],
    }


def serve0_map(learner: Learner, size: int = 11) -> list[list[float]]:
    """pi(serve0 | q0, q1) for q0, q1 in 0..size-1 (rows q0)."""
    return [[float(learner.probabilities(np.array([q0, q1], dtype=float))[0]) for q1 in range(size)]
            for q0 in range(size)]


def path_graph(seeds: int, steps: int, theta_init: Sequence[float], progress: Progress = None) -> dict[str, Any]:
    """Mean delays (Little's law) of the contextual mixture of PATH4_CONTROLLERS, MER and MaxWeight."""
    rate = sum(PATH_RATES)

    def delays(learner: Callable[[int, int], Learner]) -> list[float]:
        return [tail_mean(_queue_run(PATH_RATES, PATH4_CONTROLLERS, learner, steps, seed, PATH4_SCHEDULES,
                                     "max_weight", progress)[0]) / rate for seed in range(seeds)]
    one_hot = [[float(i == j) for i in range(len(PATH4_CONTROLLERS))] for j in range(len(PATH4_CONTROLLERS))]
    settings = {**PATH_POLICY, "theta_init": list(theta_init)}
    result = {"rates": list(PATH_RATES), "controllers": list(PATH4_CONTROLLERS), "seeds": seeds, "steps": steps,
              "policy": settings, "mer": delays(_fixed(one_hot[PATH4_CONTROLLERS.index("mer")])),
              "max_weight": delays(_fixed(one_hot[PATH4_CONTROLLERS.index("max_weight")])),
              "contextual": delays(_contextual(settings))}
    result["paired_difference"] = [c - m for c, m in zip(result["contextual"], result["mer"], strict=True)]
    return result


def chain(seeds: int, steps: int, progress: Progress = None) -> dict[str, Any]:
    """V(s_1) (gamma = CHAIN_DISCOUNT) of contextual NAC's last Theta against the (0.5, 0.5) mixture."""
    values = []
    for seed in range(seeds):
        learner = make_learner("nac", 2, chain_mdp.NUM_STATES, CHAIN_SETTINGS)
        run_rollout(ChainEnv(seed), learner, UniformStream(seed + 7), steps=steps,
                    restarts=np.random.default_rng(seed + 13), record_every=max(1, steps // 100), progress=progress)
        values.append(chain_mdp.exact_value_of_forward(chain_forward(learner), CHAIN_DISCOUNT))
    return {"seeds": seeds, "steps": steps, "policy": CHAIN_SETTINGS, "discount": CHAIN_DISCOUNT,
            "contextual": values, "mixture": chain_mdp.exact_value((0.5, 0.5), CHAIN_DISCOUNT),
            "always_forward": CHAIN_DISCOUNT ** (chain_mdp.NUM_STATES - 2)}


def chain_forward(learner: Learner) -> np.ndarray:
    """P(forward | s_j) of the learner's pi(. | s_j) mixing K1 and K2, per state."""
    return np.array([float(np.dot(learner.probabilities(chain_mdp.one_hot(j)), [k[j] for k in chain_mdp.CONTROLLERS]))
                     for j in range(chain_mdp.NUM_STATES)])
