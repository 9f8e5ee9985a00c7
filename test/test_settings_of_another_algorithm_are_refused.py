"""A settings mapping holding another algorithm's settings is refused, naming the algorithms they belong to.

Before, make_learner("spge", ..., {"actor_step_size": 0.5}) built an SPGE that never read the
step size; exp3 took critic_batch and fixed spge_rollout_length the same way. The mixer node,
which declares every learner's parameters at once, hands its learner only that learner's own
(core.learners.own_settings), so a ROS configuration is unaffected.
"""

from __future__ import annotations

import pytest

from improper_ros import make_learner
from improper_ros.core.learners import make_learner as make_named_learner
from improper_ros.core.learners import own_settings

CASES = [
    ("spge", {"actor_step_size": 0.5}, "actor_step_size (a setting of nac, ac)"),
    ("exp3", {"critic_batch": 10}, "critic_batch (a setting of nac, ac)"),
    ("fixed", {"spge_rollout_length": 100}, "spge_rollout_length (a setting of spge)"),
    ("nac", {"exp3_exploration": 0.1}, "exp3_exploration (a setting of exp3)"),
    ("spge", {"fixed_probabilities": [0.5, 0.5]}, "fixed_probabilities (a setting of fixed)"),
]


@pytest.mark.parametrize(("algorithm", "foreign", "named"), CASES)
def test_the_api_refuses_another_algorithms_setting(algorithm: str, foreign: dict, named: str) -> None:
    with pytest.raises(ValueError, match=rf"{algorithm} does not take {named.replace('(', '[(]').replace(')', '[)]')}"):
        make_learner({"algorithm": algorithm, **foreign}, num_controllers=2, state_dim=2)


@pytest.mark.parametrize(("algorithm", "foreign", "named"), CASES)
def test_the_core_factory_refuses_it_too(algorithm: str, foreign: dict, named: str) -> None:
    with pytest.raises(ValueError, match="does not take"):
        make_named_learner(algorithm, 2, 2, foreign)


def test_own_settings_and_unset_values_pass() -> None:
    make_learner({"algorithm": "spge", "spge_rollout_length": 50, "seed": 3, "actor_step_size": None}, 2, 2)
    make_learner({"algorithm": "exp3", "exp3_learning_rate": 0.1, "theta_init": [0.0, 1.0]}, 2, 2)
    make_learner({"algorithm": "fixed", "fixed_probabilities": [0.2, 0.8], "policy_features": "none"}, 2, 2)
    make_learner({"algorithm": "nac", "critic_batch": 10, "variant": "paper"}, 2, 2)


def test_the_mixers_full_set_is_cut_to_the_chosen_learners_own() -> None:
    everything = {"actor_step_size": 1.0, "critic_batch": 25, "exp3_learning_rate": 0.01,
                  "fixed_probabilities": [0.5, 0.5], "spge_rollout_length": 200, "theta_init": [0.0, 0.0], "seed": 1}
    for algorithm in ("nac", "spge", "exp3", "fixed"):
        make_named_learner(algorithm, 2, 2, own_settings(algorithm, everything))
    assert set(own_settings("exp3", everything)) == {"exp3_learning_rate", "theta_init", "seed"}
