"""The suite's inputs: learner specs from a command line or a parameter file (refused clearly when wrong), the
gymnasium tasks' bracketing rule, and the Discrete(M) gym view of an environment with its controllers inside."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gymnasium import spaces

from improper_ros.core.time_scale import TimeScale
from improper_ros.envs.controlled import QueueEnv
from improper_ros.envs.queues import QueueNetworkConfig
from improper_ros.experiments.generality.families import candidates
from improper_ros.experiments.generality.learner_specs import build_learner, parse_spec
from improper_ros.gym.controlled import ControlledGymEnv

ROOT = Path(__file__).resolve().parents[1]


def test_specs_name_an_algorithm_settings_a_label_or_a_config_file() -> None:
    assert parse_spec("default").settings == {}
    spec = parse_spec("fast=nac:discount=0.99,theta_init=[0.0, 1.0]")
    assert spec.label == "fast" and spec.settings == {"algorithm": "nac", "discount": 0.99, "theta_init": [0.0, 1.0]}
    shipped = parse_spec(f"config:{ROOT / 'config' / 'robot_demo.yaml'}")
    assert shipped.settings == {  # its seed is the bench's, the rest is the node's
        "algorithm": "halving", "halving_grid_step": 0.25, "halving_block": 500, "halving_settle": 100,
        "halving_blocks": 1, "halving_keep": 1 / 3}
    assert parse_spec("auto").settings == {"algorithm": "auto"}


def test_the_default_learner_is_autos_pick_for_the_runs_environment() -> None:
    """default = make_learner({}, task=env): nac on a stepped task (a queue network), blocks over ticks on
    one sampled in time (an env with tick_seconds), blocks over episodes on an episodic one."""
    queues = QueueEnv(QueueNetworkConfig(rates=(0.3, 0.3)), ["serve:0", "serve:1"], 0)
    assert type(build_learner({}, 2, queues.state_dim, 0, None, 1.0, task=queues)).__name__ == "ACIL"
    sampled, episodic = TimeScale(episodic=False, tick_seconds=0.05), TimeScale(episodic=True)
    ticks = build_learner({}, 2, 2, 0, None, 1.0, task=sampled)
    assert type(ticks).__name__ == "Blocks" and (ticks.config.unit, ticks.config.turn) == ("ticks", 300)
    assert build_learner({}, 2, 2, 0, None, 1.0, task=episodic).config.unit == "episodes"
    assert type(build_learner({}, 2, 2, 0, None, 1.0)).__name__ == "ACIL"  # no task: nac


@pytest.mark.parametrize(("text", "reason"), [
    ("nac:actor_step=0.1", "actor_step"), ("nac:seed=3", "set by the bench"), ("nac:discount", "name=value"),
    ("bogus", "unknown algorithm"), ("config:/nonexistent.yaml", "cannot read")])
def test_a_bad_spec_is_refused_naming_what_is_wrong(text: str, reason: str) -> None:
    with pytest.raises(ValueError, match=reason):
        parse_spec(text)


def test_a_learner_starts_where_the_task_says_unless_its_spec_sets_a_start() -> None:
    start = [0.8, 0.2]
    assert build_learner({}, 2, 2, 0, start, 1.0).output_probabilities() == pytest.approx(start)
    own = build_learner({"theta_init": [0.0, 0.0]}, 2, 2, 0, start, 1.0)
    assert own.output_probabilities() == pytest.approx([0.5, 0.5])


def test_the_rule_brackets_the_best_member_with_the_nearest_bad_ones() -> None:
    """Best at index 4 (value 0); the cut is 0.25 of the spread (10) below it: -2.5. Nearest first on each side."""
    values = [-10, -6, -3, -1, 0, -2, -2.5, -9]
    assert candidates(values) == ([2, 1, 0], [6, 7])
    with pytest.raises(ValueError, match="both sides"):
        candidates([0, -1, -10])


def test_an_env_with_its_controllers_inside_is_a_gymnasium_env_over_them() -> None:
    env = ControlledGymEnv(QueueEnv(QueueNetworkConfig(rates=(0.4, 0.4)), ("serve:0", "serve:1"), seed=0), 2)
    assert env.action_space == spaces.Discrete(2)
    first, _ = env.reset()
    observation, reward, terminated, truncated, _ = env.step(0)
    assert env.observation_space.contains(first) and env.observation_space.contains(observation)
    assert reward == -float(np.sum(observation)) and not (terminated or truncated)
    with pytest.raises(ValueError, match="controller index"):
        env.step(2)
