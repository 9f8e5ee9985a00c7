"""A continuing run (a robot on its course) is learned as one trajectory, departures and all.

The twin of the robot graph flags a departure terminated (the simulator has put the robot back at the
start) but is continuing: run_rollout logs the event as an ended episode and tells the learner
nothing ends, so the transition bootstraps from the reset state as the next state (the issue's
"departures that continue from the reset state"), as the mixer does without a done_topic. Before,
the twin was episodic and every departure was learned as a terminal state: with a large departure
penalty a long discounted horizon could then find a departure cheaper than carrying on.
"""

from __future__ import annotations

import numpy as np

from improper_ros.core.rollout import UniformStream, run_rollout
from improper_ros.envs.diffdrive_mixing import MixedFollowersEnv
from improper_ros.policies.path_followers import FollowerSpec


class DepartsEveryThird:
    """A continuing ControlledEnv that 'departs' on every third step and puts itself back at [0]."""

    state_dim = 1
    episodic = False

    def __init__(self) -> None:
        self.t = 0

    def reset(self) -> np.ndarray:
        return np.array([float(self.t % 3)])

    def step(self, controller: int) -> tuple[float, np.ndarray, bool, bool]:
        self.t += 1
        departed = self.t % 3 == 0
        return (-10.0 if departed else -1.0), np.array([float(self.t % 3)]), departed, False


class Recorder:
    theta = np.zeros(2)

    def __init__(self) -> None:
        self.seen: list[tuple[float, float, bool, bool]] = []

    def probabilities(self, state=None) -> np.ndarray:
        return np.array([0.5, 0.5])

    def restart_probability(self) -> float:
        return 0.0

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False, truncated=False) -> None:
        self.seen.append((float(state[0]), float(next_state[0]), done, truncated))


def test_the_learner_sees_one_trajectory_and_the_log_keeps_the_events() -> None:
    learner = Recorder()
    rollout = run_rollout(DepartsEveryThird(), learner, UniformStream(0), steps=6)
    assert [done for *_, done, _ in learner.seen] == [False] * 6
    # each transition's s' is the next one's s: nothing is cut, the reset state [0] follows a departure
    assert [(s, s2) for s, s2, *_ in learner.seen] == [(0, 1), (1, 2), (2, 0), (0, 1), (1, 2), (2, 0)]
    assert rollout.episode_lengths == [3, 3] and rollout.terminated == [True, True]


def test_the_robots_twin_is_continuing() -> None:
    env = MixedFollowersEnv([FollowerSpec("a", "pure_pursuit", 1.0, 1.0)])
    try:
        assert env.episodic is False
    finally:
        env.close()
