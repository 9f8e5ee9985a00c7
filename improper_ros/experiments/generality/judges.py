"""How the suite judges a policy: the same window for every policy of a task, fixed or learned or PPO's.

A policy is a function from the state to probabilities over the task's base controllers (a fixed
mixture ignores the state; a contextual mixture or PPO's greedy choice does not). Each judge gives
a dict whose "value" is higher for better; the robot's (experiments/robot/steady_state.py) adds
its track numbers.

- Window (continuing tasks: the queues): `warmup` steps, then the mean reward of the next `window`
  steps; steady state of a continuing system.
- Episodes (episodic tasks): the mean discounted return (discount 1: the return) of the first
  `count` whole episodes; every episode starts afresh, so no warm-up is needed.
- LapWindow (the robot): whole laps after a warm-up lap.

Controller draws come from UniformStream(seed), the environment is built on the same seed by the
caller: every policy of a seed sees the same noise (common random numbers).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from improper_ros.core.rollout import ControlledEnv, UniformStream, run_rollout
from improper_ros.experiments.robot.steady_state import LapWindow, judge_laps

Policy = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Window:
    warmup: int
    window: int

    def as_dict(self) -> dict[str, Any]:
        return {"kind": "window", **asdict(self)}


@dataclass(frozen=True)
class Episodes:
    count: int
    discount: float = 1.0

    def as_dict(self) -> dict[str, Any]:
        return {"kind": "episodes", **asdict(self)}


Judge = Window | Episodes | LapWindow


class FrozenPolicy:
    """A policy as the rollout's learner that never learns: probabilities(s) = policy(s)."""

    def __init__(self, policy: Policy, num_controllers: int) -> None:
        self.policy = policy
        self.theta = np.zeros(num_controllers)  # what run_rollout records; the judges read the costs only

    def probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        return np.asarray(self.policy(state), dtype=float)

    def restart_probability(self) -> float:
        return 0.0

    def observe(self, *args: Any, **kwargs: Any) -> None:
        """Nothing: a judged policy stays what it was."""


def discounted_returns(rewards: np.ndarray, lengths: list[int], discount: float) -> np.ndarray:
    """Each whole episode's sum of discount^t r_t, from the rewards of consecutive episodes and their lengths."""
    returns, start = [], 0
    for length in lengths:
        episode = rewards[start:start + length]
        returns.append(float(np.dot(discount ** np.arange(length), episode)))
        start += length
    return np.asarray(returns)


def judge_policy(judge: Judge, env: ControlledEnv, policy: Policy, num_controllers: int,
                 seed: int) -> dict[str, Any]:
    """`policy` on `env` (built on `seed` by the caller) under `judge`."""
    uniforms = UniformStream(seed)
    if isinstance(judge, LapWindow):
        return judge_laps(env, policy, uniforms, judge)
    frozen = FrozenPolicy(policy, num_controllers)
    if isinstance(judge, Window):
        run = run_rollout(env, frozen, uniforms, steps=judge.warmup + judge.window, record_every=10**9)
        return {"value": -float(np.mean(run.costs[judge.warmup:]))}
    run = run_rollout(env, frozen, uniforms, episodes=judge.count, record_every=10**9)
    returns = discounted_returns(-run.costs, run.episode_lengths, judge.discount)
    return {"value": float(np.mean(returns)), "mean_length": float(np.mean(run.episode_lengths))}

