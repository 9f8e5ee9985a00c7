"""Chain MDP: dynamics, exact values against hand recursions, the mixture is optimal."""

from __future__ import annotations

import pytest

from improper_ros.envs import chain_mdp


def test_forward_steps_reach_the_goal_with_reward_one() -> None:
    mdp = chain_mdp.ChainMDP()
    mdp.reset()
    rewards = []
    for _ in range(9):
        reward, _, done = mdp.step(chain_mdp.FORWARD)
        rewards.append(reward)
    assert rewards == [0.0] * 8 + [1.0] and done


def test_back_from_the_first_state_stays_put() -> None:
    mdp = chain_mdp.ChainMDP()
    mdp.reset()
    _, state, done = mdp.step(chain_mdp.BACK)
    assert state[0] == 1.0 and not done


@pytest.mark.parametrize("gamma", [0.9, 0.99])
def test_exact_values_match_hand_recursion_and_mixture_wins(gamma: float) -> None:
    # V(s_5) = 0.1 gamma V(s_6) + 0.9 gamma V(s_4), V(s_4) = gamma V(s_5), V(s_6) = gamma^3
    single = gamma**4 * 0.1 * gamma**4 / (1 - 0.9 * gamma**2)
    assert chain_mdp.exact_value((1.0, 0.0), gamma) == pytest.approx(single)
    assert chain_mdp.exact_value((0.0, 1.0), gamma) == pytest.approx(single)
    assert chain_mdp.exact_value((0.5, 0.5), gamma) > single
    assert chain_mdp.best_mixture(gamma) == pytest.approx(0.5)
    # the appendix's closed forms agree on the ordering, not on the numbers
    assert chain_mdp.paper_value_mixture(gamma) > chain_mdp.paper_value_single(gamma)
