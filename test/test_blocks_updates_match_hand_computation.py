"""The blocks learner's pair, step and answer, computed by hand from its own draws (core/blocks.py).

A wrong sign of the difference, a dropped normalisation, a scored settle tick, a turn that does not
switch, or an answer that is not the exponential average each fail one of these.
"""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.blocks import Blocks, BlocksConfig
from improper_ros.core.mixture import softmax

STATE = np.zeros(2)


def feed(learner: Blocks, rewards_by_sign: dict[int, float], ticks: int) -> list[tuple[int, np.ndarray]]:
    """`ticks` transitions whose reward depends only on the sign of the turn; returns (sign, pi) per tick."""
    seen = []
    for _ in range(ticks):
        sign = learner.state.sign
        seen.append((sign, learner.probabilities().copy()))
        learner.observe(STATE, 0, rewards_by_sign[sign], STATE)
    return seen


def test_one_pair_by_hand() -> None:
    """K = 4 turns of S = 2 ticks, W = 1: signs alternate every 2 ticks; the second tick of each turn is scored.

    Rewards +1 under +u and -1 under -u: J_+ = 1, J_- = -1, d = (1 - (-1)) / (2 alpha) = 2.5 (alpha 0.4);
    s = d^2 at the first estimate, so the step is eta u exactly; the answer moves by beta of it.
    """
    config = BlocksConfig(turns=4, turn=2, settle=1, perturbation=0.4, step_size=0.3, average_weight=0.25)
    learner = Blocks(config, num_controllers=3, seed=5)
    theta0, u, first = learner.theta, np.array(learner.state.direction), learner.state.sign
    assert abs(u.sum()) < 1e-12 and abs(np.linalg.norm(u) - 1.0) < 1e-12
    seen = feed(learner, {1: 1.0, -1: -1.0}, 8)
    assert [sign for sign, _ in seen] == [first, first, -first, -first] * 2
    for sign, probs in seen:
        np.testing.assert_allclose(probs, softmax(theta0 + sign * 0.4 * u))
    np.testing.assert_allclose(learner.theta, theta0 + 0.3 * u)
    np.testing.assert_allclose(learner.state.average, theta0 + 0.25 * 0.3 * u)
    np.testing.assert_allclose(learner.output_probabilities(), softmax(theta0 + 0.25 * 0.3 * u))
    assert learner.state.mean_square == pytest.approx(2.5**2)
    assert learner.stats()["updates"] == 1.0


def test_settle_ticks_are_not_scored() -> None:
    """Reward 100 on every turn's first (settle) tick, 0 otherwise: scored means are equal, d = 0, no move."""
    config = BlocksConfig(turns=4, turn=2, settle=1)
    learner = Blocks(config, num_controllers=2, seed=0)
    theta0 = learner.theta
    for tick in range(8):
        reward = 100.0 if tick % 2 == 0 else 0.0
        reward *= 1 if learner.state.sign > 0 else 3  # the settle tick's reward differs by sign: it must not count
        learner.observe(STATE, 0, reward, STATE)
    np.testing.assert_allclose(learner.theta, theta0)
    assert learner.state.mean_square == 0.0


def test_the_second_step_is_normalised_by_the_running_mean_square() -> None:
    """d_1 = 2.5 (s = 6.25), then d_2 = (-0.1 - 0.1) / 0.8 = -0.25: s = 0.9 * 6.25 + 0.1 * 0.0625,
    step = eta d_2 / sqrt(s) u_2."""
    config = BlocksConfig(turns=2, turn=2, settle=0, perturbation=0.4, step_size=0.3, square_weight=0.1)
    learner = Blocks(config, num_controllers=3, seed=1)
    feed(learner, {1: 1.0, -1: -1.0}, 4)
    theta1, u2 = learner.theta, np.array(learner.state.direction)
    feed(learner, {1: -0.1, -1: 0.1}, 4)
    s = 0.9 * 6.25 + 0.1 * 0.0625
    np.testing.assert_allclose(learner.theta, theta1 + 0.3 * (-0.25) / np.sqrt(s) * u2)
    assert learner.state.mean_square == pytest.approx(s)


def test_episodes_unit_scores_whole_episode_returns() -> None:
    """K = 4 turns of one episode: J = the sign's mean episode return."""
    config = BlocksConfig(turns=4, turn_episodes=1, perturbation=0.5, step_size=0.2, unit="episodes")
    learner = Blocks(config, num_controllers=2, seed=3)
    theta0, u, first = learner.theta, np.array(learner.state.direction), learner.state.sign
    lengths = [3, 1, 2, 4]
    returns = {1: [], -1: []}
    for length in lengths:
        sign = learner.state.sign
        total = 0.0
        for step in range(length):
            reward = (2.0 if sign > 0 else 1.0) + step
            total += reward
            learner.observe(STATE, 0, reward, STATE, done=step == length - 1, truncated=False)
        returns[sign].append(total)
    assert len(returns[first]) == 2 and len(returns[-first]) == 2
    d = (np.mean(returns[1]) - np.mean(returns[-1])) / (2 * 0.5)
    np.testing.assert_allclose(learner.theta, theta0 + 0.2 * np.sign(d) * u)


def test_a_checkpoint_mid_pair_continues_exactly() -> None:
    config = BlocksConfig(turns=4, turn=5, settle=2)
    rewards = np.random.default_rng(9).normal(size=300)
    a = Blocks(config, 3, seed=4)
    for r in rewards[:133]:
        a.observe(STATE, 0, float(r), STATE)
    b = Blocks(config, 3, seed=99)
    b.load_state_dict(a.state_dict())
    for r in rewards[133:]:
        a.observe(STATE, 0, float(r), STATE)
        b.observe(STATE, 0, float(r), STATE)
        np.testing.assert_array_equal(a.probabilities(), b.probabilities())
    assert a.state_dict() == b.state_dict()


def test_the_step_decays_with_the_estimates() -> None:
    """k0 = 2: the third estimate (k = 2 before it) steps eta / sqrt(1 + 2 / 2) along its u, signed by d."""
    config = BlocksConfig(turns=2, turn=1, settle=0, step_size=0.4, step_decay=2.0, square_weight=1.0)
    learner = Blocks(config, num_controllers=2, seed=2)
    for _ in range(2):
        feed(learner, {1: 1.0, -1: 0.0}, 2)
    theta2, u3 = learner.theta, np.array(learner.state.direction)
    feed(learner, {1: 1.0, -1: 0.0}, 2)
    np.testing.assert_allclose(learner.theta, theta2 + 0.4 / np.sqrt(2.0) * u3)  # rho = 1: d / sqrt(s) = 1


def test_auto_learns_over_ticks_until_an_episode_ends() -> None:
    """auto: the first done drops the estimate in progress and turns the unit to episodes for good."""
    learner = Blocks(BlocksConfig(turns=2, turn=3, settle=0, turn_episodes=1), num_controllers=2, seed=0)
    for _ in range(6):
        learner.observe(STATE, 0, 1.0, STATE)
    assert learner.state.mode == "ticks" and learner.state.updates == 1
    learner.observe(STATE, 0, 1.0, STATE)
    learner.observe(STATE, 0, 1.0, STATE, done=True)
    assert learner.state.mode == "episodes" and learner.state.turn == 0 and learner.state.counts == [0, 0]
    for _ in range(2):  # two one-tick episodes: one turn of each sign
        learner.observe(STATE, 0, 1.0, STATE, done=True)
    assert learner.state.updates == 2


@pytest.mark.parametrize("field, value, message", [
    ("turns", 3, "turns"), ("settle", 5, "settle"), ("perturbation", 0.0, "perturbation"),
    ("unit", "laps", "unit"), ("square_weight", 1.5, "square_weight"), ("turn", 2.5, "turn"),
    ("step_decay", -1.0, "step_decay"),
])
def test_bad_settings_are_refused_by_name(field: str, value: object, message: str) -> None:
    config = BlocksConfig(turns=4, turn=3, settle=1)
    setattr(config, field, value)
    with pytest.raises(ValueError, match=message):
        Blocks(config, 3)


def test_a_checkpoint_of_another_blocks_learner_is_refused_and_changes_nothing() -> None:
    with_context = Blocks(BlocksConfig(turns=2, turn=4, settle=1, context=[0]), 2, seed=1)
    without = Blocks(BlocksConfig(turns=2, turn=4, settle=1), 2, seed=1)
    for learner in (with_context, without):
        for t in range(9):
            learner.observe(np.array([np.sin(t), 0.0]), 0, float(t % 3), STATE)
    before = without.state_dict()
    with pytest.raises(ValueError, match="context"):
        without.load_state_dict(with_context.state_dict())
    assert without.state_dict() == before
    restored = Blocks(BlocksConfig(turns=2, turn=4, settle=1, context=[0]), 2, seed=7)
    restored.load_state_dict(with_context.state_dict())
    assert restored.state_dict() == with_context.state_dict()
