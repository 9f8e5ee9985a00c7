"""The gradient check (evaluate/gradient_check.py) on the robot twin and on the queues.

At the uniform mixture of each course the mean update of the robot's gradient learner
(GRADIENT_LEARNER of experiments/robot/twin.py: blocks, which the robot configurations shipped
before halving; halving races fixed mixtures and makes no update to check), theta frozen there and
put back after every update, has a cosine of at least 0.5 with the finite-difference gradient of
the mean reward, whose runs share the seed's controller draws.
On the two queues at (0.4, 0.4) from pi = 0.8, NAC's update points the way the
finite differences do.

Measured at this test's sizes by `bench/gradient_check.py --courses chicane --no-queues --seeds 0,1
--ticks 12000` and `--courses rounded_rectangle --seeds 0,1 --ticks 12000`, when these blocks settings
were the shipped ones (cosine of the seed means; per seed in brackets): blocks 0.87 (0.91, 0.86) on
the chicane, 0.66 (0.90, 0.31) on the rounded rectangle; NAC on the queues 1.00 (1.00, 1.00). NAC's
robust default at uniform on the robot, beside it in the bench, was 0.62 (0.83, 0.46) on the chicane
and 0.68 (0.84, 0.49) on the rounded rectangle: on today's continuing twin it no longer points the
wrong way there.
"""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.api.learn import make_learner
from improper_ros.envs.controlled import QueueEnv
from improper_ros.envs.queues import QueueNetworkConfig
from improper_ros.evaluate.gradient_check import (
    cosine,
    diagnose_gradient,
    finite_difference,
    frozen_updates,
    mean_reward_after,
)
from improper_ros.experiments.robot.twin import GRADIENT_LEARNER, followers_of, shipped_config, twin

FD_TICKS, WARMUP, FD_STEP = 3_600, 600, 0.5  # each fixed mixture: 30 s settling, then 150 s judged
TICKS = 12_000  # of the frozen learner: 20 of the shipped learner's estimates
SEEDS = (0, 1)


def robot(course: str):
    return twin(course, followers_of(shipped_config(course))), GRADIENT_LEARNER


def mean_update(settings: dict, make_env, seed: int) -> np.ndarray:
    env = make_env(seed)
    try:
        learner = make_learner({**settings, "theta_init": [0.0, 0.0, 0.0], "seed": seed}, 3, env.state_dim, task=env)
        return frozen_updates(learner, env, TICKS, seed).mean
    finally:
        env.close()


@pytest.fixture(scope="module", params=["chicane", "rounded_rectangle"])
def course(request):
    make_env, settings = robot(request.param)
    gradient = np.mean([finite_difference(make_env, np.zeros(3), seed, FD_STEP, FD_TICKS, mean_reward_after(WARMUP))
                        for seed in SEEDS], axis=0)
    return request.param, make_env, settings, gradient


def test_the_robot_blocks_learner_points_uphill_at_uniform(course) -> None:
    name, make_env, settings, gradient = course
    update = np.mean([mean_update(settings, make_env, seed) for seed in SEEDS], axis=0)
    assert cosine(update, gradient) >= 0.5, (name, update, gradient)


def test_nac_on_the_queues_points_the_way_the_backlog_falls() -> None:
    network = QueueNetworkConfig(rates=(0.4, 0.4))
    check = diagnose_gradient("nac", lambda seed: QueueEnv(network, ["serve:0", "serve:1"], seed), [0.8, 0.2],
                              seeds=(0, 1), ticks=5_000, fd_step=0.3, fd_ticks=5_000, warmup=1_000)
    assert np.all(check.cosines > 0.0), check.as_dict()
    # serving the starved queue more is what both say (theta_1 up)
    assert check.updates.mean(axis=0)[1] > 0 and check.finite_differences.mean(axis=0)[1] > 0


def test_an_earlier_finite_difference_estimate_is_reused_and_a_wrong_one_refused_before_any_run() -> None:
    network = QueueNetworkConfig(rates=(0.4, 0.4))
    built: list[int] = []

    def make_env(seed: int) -> QueueEnv:
        built.append(seed)
        return QueueEnv(network, ["serve:0", "serve:1"], seed)

    sizes = {"seeds": (0,), "ticks": 2_000, "fd_step": 0.3, "fd_ticks": 2_000, "warmup": 500}
    first = diagnose_gradient("nac", make_env, [0.8, 0.2], **sizes)
    assert len(built) == 1 + 4  # the frozen learner's run, then 2 M fixed-mixture runs
    again = diagnose_gradient("nac", make_env, [0.8, 0.2], finite_differences=first.finite_differences, **sizes)
    assert len(built) == 1 + 4 + 1  # only the learner's run
    np.testing.assert_array_equal(again.finite_differences, first.finite_differences)
    np.testing.assert_allclose(again.updates, first.updates)
    built.clear()
    for wrong in ([[0.1, 0.2, 0.3]], [[0.1, 0.2], [0.3, 0.4]]):
        with pytest.raises(ValueError, match="finite_differences must be 1 rows of 2"):
            diagnose_gradient("nac", make_env, [0.8, 0.2], finite_differences=wrong, **sizes)
    assert built == []
