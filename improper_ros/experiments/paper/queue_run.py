"""One in-process queue run: a queue network, its base schedulers and a mixture learner.

The same loop the ROS graph runs (sim -> controllers -> mixer), collapsed into one process by
rollout.run_rollout, so thousands of ticks take milliseconds. The backlog after a slot is the
step's cost (the queue reward is -sum(Q)).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from improper_ros.core.learner import Learner
from improper_ros.core.rollout import Rollout, UniformStream, run_rollout
from improper_ros.envs.controlled import QueueEnv
from improper_ros.envs.queues import QueueNetworkConfig


def run_queue(
    network: QueueNetworkConfig,
    controllers: Sequence[str],
    make_learner: Callable[[int, int], Learner],
    steps: int,
    seed: int,
    record_every: int = 100,
    tie_break: str = "random",
    progress: Callable[[int], None] | None = None,
) -> Rollout:
    """`steps` slots; make_learner(num_controllers, state_dim) builds the learner.

    Controller draws come from seed + 7 and restart draws (a learner asking for s' ~ rho) from
    seed + 13; the arrivals and the schedulers' tie-breaks from `seed` as in QueueEnv.
    """
    env = QueueEnv(network, controllers, seed, tie_break)
    learner = make_learner(len(controllers), env.state_dim)
    return run_rollout(
        env, learner, UniformStream(seed + 7), steps=steps,
        restarts=np.random.default_rng(seed + 13),
        record_every=record_every, progress=progress,
    )
