"""core/halving.py by hand: the grid, the blocks each round plays, what is scored, who is kept, the winner,
the context baseline's correction, and a checkpoint that resumes the race exactly or is refused.

The rewards are chosen so that a wrong sign (keeping the worst), scoring the settling ticks, a
round that does not double its blocks, or a baseline left out each pick another mixture or give
other scores, which the tests compare exactly (test_mutants_of_the_update_rules_fail_tests.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from improper_ros.core.halving import Halving, HalvingConfig, simplex_grid
from improper_ros.core.learners import make_learner


def test_the_grid_is_every_multiple_of_the_step() -> None:
    assert len(simplex_grid(3, 0.25)) == 15 and len(simplex_grid(3, 0.5)) == 6 and len(simplex_grid(2, 0.1)) == 11
    for point in simplex_grid(3, 0.25):
        assert sum(point) == pytest.approx(1.0) and all(p * 4 == round(p * 4) for p in point)


def _value(arm: np.ndarray) -> float:
    """The mean reward of a mixture held: best at (0, 1, 0), then (0, 0.5, 0.5), ..."""
    return -float(np.sum((arm - np.array([0.0, 1.0, 0.0])) ** 2))


def _race(learner: Halving, settle_reward: float = 0.0) -> list[tuple[int, tuple[float, ...]]]:
    """Feed each tick the value of the mixture the learner plays (settle_reward on the settling ticks, which
    must not count); the (round, mixture) of every block, in order."""
    c, played = learner.config, []
    state = np.zeros(1)
    while learner.state.winner < 0:
        arm = learner.probabilities()
        played.append((learner.state.round, tuple(arm)))
        for tick in range(c.block):
            reward = settle_reward if tick < c.settle else _value(arm)
            learner.observe(state, 0, reward, state)
    return played


def test_rounds_double_their_blocks_keep_the_best_third_and_end_on_the_best() -> None:
    learner = Halving(HalvingConfig(grid_step=0.5, block=4, settle=1, blocks=1, keep=1 / 3), 3, seed=0)
    assert learner.output_probabilities() == pytest.approx([1 / 3] * 3)  # the start before any score
    played = _race(learner, settle_reward=100.0)  # a settling tick that counted would make its mixture win
    rounds = [r for r, _ in played]
    # 6 mixtures x 1 block, then ceil(6/3) = 2 mixtures x 2 blocks, then one is left
    assert rounds == [0] * 6 + [1] * 4
    assert sorted(arm for r, arm in played if r == 0) == sorted(simplex_grid(3, 0.5))
    second = sorted({arm for r, arm in played if r == 1})
    assert second == [(0.0, 0.5, 0.5), (0.0, 1.0, 0.0)]  # the two best by _value: -0.5 and 0; the rest <= -1.5
    assert learner.probabilities() == pytest.approx([0.0, 1.0, 0.0])
    assert learner.output_probabilities() == pytest.approx([0.0, 1.0, 0.0])
    # scores: the mean of the scored ticks (block - settle per block), every block the mixture played
    scores = learner.scores()
    for i, arm in enumerate(learner.state.arms):
        assert scores[i] == pytest.approx(_value(np.array(arm)))
    blocks_played = {arm: sum(1 for _, a in played if a == arm) for arm in map(tuple, learner.state.arms)}
    assert [learner.state.counts[i] for i in range(6)] == [3 * blocks_played[tuple(a)] for a in learner.state.arms]
    # once decided, the winner is held and nothing more is scored
    before = list(learner.state.counts)
    learner.observe(np.zeros(1), 0, -1e6, np.zeros(1))
    assert learner.state.counts == before and learner.probabilities() == pytest.approx([0.0, 1.0, 0.0])


def test_a_larger_first_round_and_the_leader_as_the_answer_so_far() -> None:
    learner = Halving(HalvingConfig(grid_step=0.5, block=2, settle=0, blocks=2, keep=0.5), 3, seed=3)
    state = np.zeros(1)
    for _ in range(6 * 2 * 2 - 2):  # all but the last block of round 0 (6 mixtures x 2 blocks x 2 ticks)
        learner.observe(state, 0, _value(learner.probabilities()), state)
        if min(learner.state.counts) == 0:
            assert learner.output_probabilities() == pytest.approx([1 / 3] * 3)
    assert learner.state.round == 0 and min(learner.state.counts) > 0
    assert learner.output_probabilities() == pytest.approx([0.0, 1.0, 0.0])  # the leader so far
    for _ in range(2):
        learner.observe(state, 0, _value(learner.probabilities()), state)
    # ceil(0.5 x 6) = 3 kept, each for 2 x 2 = 4 blocks
    assert learner.state.round == 1 and len(learner.state.active) == 3 and len(learner.state.schedule) == 12


def test_the_context_baseline_takes_out_what_the_place_adds() -> None:
    """Two controllers; the mixture (1, 0) is better by 0.1, but each of its blocks meets the bad part of the
    course (feature 1, reward -1 there) and (0, 1) the good part. Without the baseline (0, 1) wins; with it,
    (1, 0)."""
    def run(context: list[int]) -> Halving:
        learner = Halving(HalvingConfig(grid_step=1.0, block=50, settle=0, blocks=2, keep=0.5, context=context), 2,
                          seed=1)
        rng = np.random.default_rng(0)
        while learner.state.winner < 0:
            arm = learner.probabilities()
            bad_place = arm[0] == 1.0
            for _ in range(learner.config.block):
                place = float(rng.random() < (0.8 if bad_place else 0.2))
                state = np.array([place])
                reward = (0.1 if arm[0] == 1.0 else 0.0) - place
                learner.observe(state, 0, reward, state)
        return learner

    assert run([]).output_probabilities() == pytest.approx([0.0, 1.0])
    assert run([0]).output_probabilities() == pytest.approx([1.0, 0.0])


def test_a_checkpoint_resumes_the_race_exactly_and_bad_ones_change_nothing() -> None:
    config = HalvingConfig(grid_step=0.5, block=5, settle=2, blocks=1, context=[0])
    a, b = Halving(config, 3, seed=7), Halving(config, 3, seed=99)
    rng = np.random.default_rng(1)
    for _ in range(17):
        s = rng.random(1)
        a.observe(s, 0, float(rng.random()), s)
    b.load_state_dict(a.state_dict())
    for _ in range(40):
        s = rng.random(1)
        r = float(rng.random())
        assert a.probabilities() == pytest.approx(b.probabilities())
        a.observe(s, 0, r, s)
        b.observe(s, 0, r, s)
    assert a.scores() == pytest.approx(b.scores(), nan_ok=True)
    fresh = Halving(config, 3, seed=5)
    before = fresh.state_dict()
    bad = a.state_dict()
    bad["arms"][0] = [0.5, 0.5, 0.5]
    with pytest.raises(ValueError, match="arms"):
        fresh.load_state_dict(bad)
    with pytest.raises(ValueError, match="another learner"):
        fresh.load_state_dict(Halving(HalvingConfig(grid_step=0.25, context=[0]), 3).state_dict())
    assert fresh.state_dict() == before


def test_settings_are_checked_and_the_factory_builds_it() -> None:
    for bad, field in [({"grid_step": 0.3}, "grid_step"), ({"block": 0}, "block"), ({"settle": 600}, "settle"),
                       ({"keep": 1.0}, "keep"), ({"blocks": 0}, "blocks")]:
        with pytest.raises(ValueError, match=field):
            HalvingConfig(**bad).validate(3)
    learner = make_learner("halving", 3, 5, {"halving_grid_step": 0.5, "halving_context": "4", "seed": 2})
    assert isinstance(learner, Halving) and learner.config.context == [4] and len(learner.state.arms) == 6
    with pytest.raises(ValueError, match="halving does not take blocks_turn"):
        make_learner("halving", 3, 5, {"blocks_turn": 300})
    assert math.isfinite(float(np.sum(np.exp(learner.theta))))  # theta: log of the mixture, floored
