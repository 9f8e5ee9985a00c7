"""One in-process run: queue network + base schedulers + a mixture learner.

This is the same loop the ROS graph runs (sim -> controllers -> mixer),
collapsed into one process so that thousands of ticks take milliseconds.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from improper_ros.core.learner import Learner
from improper_ros.core.mixture import sample
from improper_ros.envs.queues import QueueNetwork, QueueNetworkConfig
from improper_ros.policies.queue_policies import make_queue_policy


@dataclass
class QueueRunResult:
    seed: int
    steps: list[int]  # checkpoints (tick counts)
    probabilities: list[list[float]]  # pi at each checkpoint
    backlog: np.ndarray  # sum of queue lengths after every tick
    final_probabilities: list[float]


def run_queue(
    network: QueueNetworkConfig,
    controllers: Sequence[str],
    make_learner: Callable[[int, int], Learner],
    steps: int,
    seed: int,
    record_every: int = 100,
    tie_break: str = "random",
    progress: Callable[[int], None] | None = None,
) -> QueueRunResult:
    """Run `steps` ticks; make_learner(num_controllers, state_dim) builds the learner."""
    env = QueueNetwork(network, seed=seed)
    policies = [
        make_queue_policy(spec, env.schedules, tie_break=tie_break, seed=seed + 1000 * (i + 1))
        for i, spec in enumerate(controllers)
    ]
    learner = make_learner(len(policies), env.num_queues)
    uniforms = np.random.default_rng(seed + 7).random(steps).tolist()
    backlog = np.empty(steps)
    checkpoints, history = [0], [learner.probabilities().tolist()]
    state = env.reset()
    for t in range(steps):
        probs = learner.probabilities()
        m = sample(probs, uniforms[t])
        reward, next_state = env.step(policies[m](state))
        learner.observe(state, m, reward, next_state)
        backlog[t] = -reward
        state = next_state
        if (t + 1) % record_every == 0:
            checkpoints.append(t + 1)
            history.append(learner.probabilities().tolist())
            if progress is not None:
                progress(record_every)
    return QueueRunResult(seed, checkpoints, history, backlog, learner.probabilities().tolist())
