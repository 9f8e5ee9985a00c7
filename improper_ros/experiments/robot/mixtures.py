"""The robot's five policies in process: each base follower alone, uniform, the best fixed mixture on a
grid, and the mixture learned online (ACIL through rollout.run_rollout on the twin of the ROS graph).

Every policy is judged the same way: held as a fixed mixture for EVAL_SECONDS of sim time from the
course's start, with the controller draws of UniformStream(seed); metrics are mean and max
|cross-track error| over every physics step, track departures, mean lap time and switches per second.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from improper_ros.core.baselines import FixedMixture
from improper_ros.core.learners import make_learner
from improper_ros.core.rollout import UniformStream, run_rollout
from improper_ros.envs.diffdrive import DiffDriveConfig
from improper_ros.envs.diffdrive_mixing import MixedFollowersEnv
from improper_ros.experiments.robot.follower_rule import TICK_HZ
from improper_ros.policies.path_followers import FollowerSpec

EVAL_SECONDS = 30.0
LEARN_SETTINGS: dict[str, Any] = {"variant": "robust"}


@dataclass(frozen=True)
class PolicyResult:
    probabilities: tuple[float, ...]
    mean_abs_cte: float
    max_abs_cte: float
    departures: int
    mean_lap_time: float  # nan when no lap was completed
    switches_per_second: float

    def as_dict(self) -> dict[str, Any]:
        return {"probabilities": list(self.probabilities), "mean_abs_cte": self.mean_abs_cte,
                "max_abs_cte": self.max_abs_cte, "departures": self.departures,
                "mean_lap_time": self.mean_lap_time, "switches_per_second": self.switches_per_second}


def evaluate_fixed(specs: Sequence[FollowerSpec], course: str, probabilities: Sequence[float], seed: int,
                   seconds: float = EVAL_SECONDS, course_file: str = "") -> PolicyResult:
    """`probabilities` held for `seconds` on `course` (or the course in `course_file`)."""
    env = MixedFollowersEnv(specs, DiffDriveConfig(course=course, course_file=course_file))
    try:
        probs = np.asarray(probabilities, dtype=float)
        rollout = run_rollout(env, FixedMixture(list(probs), len(specs)), UniformStream(seed),
                              steps=int(round(seconds * TICK_HZ)), record_every=10**9)
        stats = env.robot.stats
        switches = int(np.count_nonzero(np.diff(rollout.selected)))
        return PolicyResult(tuple(float(p) for p in probs), stats.mean_abs_cte, stats.max_abs_cte, stats.departures,
                            float(np.mean(stats.lap_times)) if stats.lap_times else float("nan"),
                            switches / seconds)
    finally:
        env.close()


def learn_mixture(specs: Sequence[FollowerSpec], course: str, ticks: int, seed: int,
                  settings: dict[str, Any] | None = None, algorithm: str = "nac",
                  course_file: str = "") -> np.ndarray:
    """The learner's answer (output_probabilities) after `ticks` ticks of online learning from uniform."""
    env = MixedFollowersEnv(specs, DiffDriveConfig(course=course, course_file=course_file))
    try:
        learner = make_learner(algorithm, len(specs), MixedFollowersEnv.state_dim,
                               {**LEARN_SETTINGS, **(settings or {}), "seed": seed})
        run_rollout(env, learner, UniformStream(seed + 1_000), steps=ticks, record_every=10**9)
        return learner.output_probabilities()
    finally:
        env.close()
