"""gymnasium: every registered environment passes check_env; ImproperEnv chooses among base policies;
the rebuilt environments give the paper's environments' runs exactly, on the same seeds."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

import improper_ros.gym
from improper_ros import learn_mixture, make_learner
from improper_ros.api.controlled import PoliciesOnEnv
from improper_ros.core.rollout import UniformStream, run_rollout
from improper_ros.envs.controlled import CartpoleControlledEnv, ChainEnv, episode_seed
from improper_ros.experiments.paper.cases import CASES
from improper_ros.experiments.paper.runner import make_learner as paper_learner
from improper_ros.experiments.paper.runner import run_trial
from improper_ros.gym import ImproperEnv
from improper_ros.gym.envs import ChainMDPEnv, TwoQueueEnv, chain_policy, linear_force_policy
from improper_ros.policies.queue_policies import make_queue_policy

CASES_BY_NAME = {case.name: case for case in CASES}


@pytest.mark.parametrize("env_id", sorted(improper_ros.gym.ENVIRONMENTS))
def test_registered_env_passes_the_checker(env_id: str) -> None:
    env = gymnasium.make(env_id, disable_env_checker=True)
    try:
        check_env(env.unwrapped, skip_render_check=True)
        observation, info = env.reset(seed=3)
        assert env.observation_space.contains(observation) and info == {}
        result = env.step(env.action_space.sample())
        assert len(result) == 5 and isinstance(result[2], bool) and isinstance(result[3], bool)
    finally:
        env.close()


def test_improper_env_over_a_classic_control_task_passes_the_checker_and_applies_the_chosen_policy() -> None:
    base = gymnasium.make("CartPole-v1")
    env = ImproperEnv(base, [lambda obs: 0, lambda obs: 1])
    assert env.action_space == spaces.Discrete(2) and env.observation_space == base.observation_space
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    _, _, _, _, info = env.step(1)
    assert info["base_action"] == 1
    with pytest.raises(ValueError, match="controller index in 0..1"):
        env.step(2)
    env.close()


def test_two_queue_env_runs_the_paper_trial_exactly() -> None:
    """run_trial of nac_equal_rates (the paper's queue pipeline) and the same learner, stream and seeds on
    improper_ros/TwoQueue-v0 with the case's schedulers as policies: identical pi trajectories."""
    case, seed, steps = CASES_BY_NAME["nac_equal_rates"], 4, 3000
    paper = run_trial(case, "nac", "default", steps, seed)
    env = TwoQueueEnv(rates=case.rates, buffer=case.buffer)
    schedulers = [make_queue_policy(spec, env.net.schedules, tie_break=case.tie_break, seed=seed + 1000 * (i + 1))
                  for i, spec in enumerate(case.controllers)]
    policies = [lambda obs, scheduler=scheduler: scheduler(obs.tolist()) for scheduler in schedulers]
    learner = paper_learner("nac", "default", case, seed, 2)
    rollout = run_rollout(PoliciesOnEnv(env, policies, seed), learner, UniformStream(seed + 7), steps=steps,
                          restarts=np.random.default_rng(seed + 13), record_every=case.record_every)
    assert np.abs(paper.probabilities[-1] - paper.probabilities[0]).max() > 0.01  # it learned something
    np.testing.assert_array_equal(rollout.probabilities, paper.probabilities)


def test_chain_env_runs_the_paper_chain_exactly() -> None:
    seed, steps = 2, 2000
    old = run_rollout(ChainEnv(seed), make_learner("spge", 2, 10), UniformStream(seed), steps=steps,
                      restarts=np.random.default_rng(seed + 13))
    draws = np.random.default_rng(seed + 31)  # ChainEnv's controller draws: one generator for both
    new = run_rollout(PoliciesOnEnv(ChainMDPEnv(), [chain_policy(0, draws), chain_policy(1, draws)], seed),
                      make_learner("spge", 2, 10), UniformStream(seed), steps=steps,
                      restarts=np.random.default_rng(seed + 13))
    assert old.episodes > 10
    np.testing.assert_array_equal(new.probabilities, old.probabilities)
    assert new.episode_lengths == old.episode_lengths and new.restarts == old.restarts


def test_cartpole_env_steps_the_paper_cartpole_exactly() -> None:
    from improper_ros.envs.cartpole import CartpoleEnv

    gains = [np.array([-1.0, -2.0, -30.0, -5.0]), np.array([-0.5, -1.5, -25.0, -4.0])]
    controllers = [0, 1, 1, 0] * 30
    with CartpoleEnv() as sim:
        old = CartpoleControlledEnv(gains, sim, seed=5)
        old_states = [old.reset()]
        old_steps = [old.step(m) for m in controllers]
    env = ImproperEnv(gymnasium.make("improper_ros/Cartpole-v0"), [linear_force_policy(k) for k in gains])
    new_states = [env.reset(seed=episode_seed(5, 0))[0]]
    new_steps = [env.step(m) for m in controllers]
    env.close()
    np.testing.assert_array_equal(new_states[0], old_states[0])
    for (reward, state, fell, cut), (observation, new_reward, terminated, truncated, _) in zip(
            old_steps, new_steps, strict=True):
        np.testing.assert_array_equal(observation, state)
        assert (new_reward, terminated, truncated) == (reward, fell, cut)


def test_learn_mixture_takes_a_gymnasium_env_and_policies() -> None:
    """SPGE on improper_ros/ChainMDP-v0 (made by gymnasium, time limit 200) over its two base controllers."""
    draws = np.random.default_rng(0)
    env = gymnasium.make("improper_ros/ChainMDP-v0")
    result = learn_mixture(env, [chain_policy(0, draws), chain_policy(1, draws)], "spge", steps=2000, seed=0)
    assert result.episodes > 10 and np.all(result.episode_returns == 1.0)
    assert result.probabilities.shape[1] == 2 and result.steps[-1] == 2000


def test_discrete_and_tuple_observations_reach_the_learner_as_gymnasium_flattens_them() -> None:
    """FrozenLake's Discrete(16) cell is one-hot (16 values, not a cell number a linear critic would
    rank), Blackjack's Tuple of three Discretes 32 + 11 + 2 = 45 one-hot values; a Box stays as it is."""
    lake = PoliciesOnEnv(gymnasium.make("FrozenLake-v1"), [lambda o: 1, lambda o: 2], seed=0)
    start = lake.reset()
    assert lake.state_dim == 16 and start.shape == (16,) and start[0] == 1.0 and start.sum() == 1.0
    _, state, _, _ = lake.step(0)
    assert state.shape == (16,) and state.sum() == 1.0
    cards = PoliciesOnEnv(gymnasium.make("Blackjack-v1"), [lambda o: 0, lambda o: 1], seed=0)
    assert cards.state_dim == 45 and cards.reset().sum() == 3.0
    pole = PoliciesOnEnv(gymnasium.make("CartPole-v1"), [lambda o: 0], seed=0)
    observation, _ = gymnasium.make("CartPole-v1").reset(seed=0)
    np.testing.assert_array_equal(pole.reset(), observation.astype(float))
    result = learn_mixture(gymnasium.make("FrozenLake-v1"), [lambda o: 1, lambda o: 2], "nac", steps=300, seed=0)
    assert result.steps[-1] == 300 and result.episodes >= 1
