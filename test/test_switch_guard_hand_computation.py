"""The guarded switch (core/switch_guard.py): its per-segment terms and a look by hand, its
segmenting and looks, and its safety on a bandit whose segments are independent by construction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from improper_ros.core.switch_guard import GuardSettings, SwitchGuard, guard_look, segment_differences


def test_segment_terms_by_hand() -> None:
    # weights [[2, 1], [0.5, 0]]; G = [0.75, 0.5]; b = 0: D = mean_t (w - 1) r' = [(1 + 0) / 2, (-0.5 * 0 - 1) / 2]
    ratios, rewards = np.array([[2.0, 0.5], [0.5, 0.0]]), np.array([[1.0, 0.5], [0.0, 1.0]])
    differences, trusted = segment_differences(ratios, rewards)
    assert trusted == pytest.approx([0.75, 0.5])
    assert differences == pytest.approx([0.5, -0.5])
    # b = 0.5: D = [(1 * 0.5 + 0 * 0) / 2, (-0.5 * -0.5 + -1 * 0.5) / 2]
    assert segment_differences(ratios, rewards, 0.5)[0] == pytest.approx([0.25, -0.125])


def _segment(controllers: list[int], rewards: list[float]) -> tuple[np.ndarray, ...]:
    return (np.zeros((len(controllers), 1)), np.array(controllers), np.full((len(controllers), 2), 0.5),
            np.array(rewards))


def test_one_look_by_hand() -> None:
    """Trusted (0.5, 0.5), candidate (0.75, 0.25): ratio 1.5 for controller 0, 0.5 for 1. Segments of 2:
    [0, 0] rewards [1, 1]: w 1.5, 2.25; [1, 0] [0, 1]: w 0.5, 0.75; [0, 1] [1, 0]: w 1.5, 0.75. G = 1, 0.5,
    0.5. student_t: b = mean r' = 2/3, D_i = mean_t (w - 1)(r' - 2/3) = 0.291667, 0.125, 0.166667; mean
    0.194444, s 0.086736; look 1 at confidence 0.9 spends 0.05, t_{0.95, 2} = 2.919986."""
    settings = GuardSettings(confidence=0.9, window=6, period=6, segment=2, bound="student_t",
                             reward_low=0.0, reward_high=1.0)
    segments = [_segment([0, 0], [1, 1]), _segment([1, 0], [0, 1]), _segment([0, 1], [1, 0])]
    look = guard_look(1, 5, "c", segments, lambda state: np.array([0.75, 0.25]), settings)
    assert look.delta == pytest.approx(0.05)
    assert look.difference_bound == pytest.approx(0.194444 - 2.919986 * 0.086736 / math.sqrt(3), abs=1e-5)
    assert look.trusted_value == pytest.approx(2 / 3)
    assert look.estimate == pytest.approx(2 / 3 + 0.194444, abs=1e-5)
    assert look.bound == pytest.approx(2 / 3 + look.difference_bound)
    assert look.switched  # 0.048220 > 0
    # the concentration bound, b = 0: D = X - G = 0.875, -0.125, 0.25 on three segments, too few to choose c
    bernstein = guard_look(1, 5, "c", segments, lambda state: np.array([0.75, 0.25]),
                           GuardSettings(confidence=0.9, window=6, period=6, segment=2, reward_low=0.0,
                                         reward_high=1.0))
    assert bernstein.difference_bound == -math.inf and not bernstein.switched


def test_rewards_are_scaled_by_the_range_and_reported_in_reward_units() -> None:
    unit = GuardSettings(window=6, period=6, segment=2, bound="student_t", reward_low=0.0, reward_high=1.0)
    scaled = GuardSettings(window=6, period=6, segment=2, bound="student_t", reward_low=-10.0, reward_high=10.0)
    segments = [_segment([0, 0], [1, 1]), _segment([1, 0], [0, 1]), _segment([0, 1], [1, 0])]
    moved = [(s[0], s[1], s[2], 20 * s[3] - 10) for s in segments]  # r = 20 r' - 10
    candidate = lambda state: np.array([0.75, 0.25])  # noqa: E731
    a, b = guard_look(1, 5, "c", segments, candidate, unit), guard_look(1, 5, "c", moved, candidate, scaled)
    assert b.trusted_value == pytest.approx(20 * a.trusted_value - 10)
    assert b.difference_bound == pytest.approx(20 * a.difference_bound)
    assert b.bound == pytest.approx(20 * a.bound - 10)


def test_a_gap_in_the_ticks_starts_a_new_segment_and_looks_come_every_period() -> None:
    settings = GuardSettings(window=8, period=5, segment=2, bound="student_t", reward_low=0.0, reward_high=1.0)
    guard = SwitchGuard(np.array([0.5, 0.5]), lambda state: np.array([0.5, 0.5]), "same", settings)
    looks = [guard.observe(tick, np.zeros(1), 0, np.array([0.5, 0.5]), 0.5) for tick in (0, 1, 2, 4, 5)]
    assert looks[:4] == [None] * 4
    assert looks[4].look == 1 and looks[4].segments == 2  # ticks 0-1 and 4-5; tick 2 was cut off by the gap
    for tick in range(6, 16):
        guard.observe(tick, np.zeros(1), 0, np.array([0.5, 0.5]), 0.5)
    assert guard.looks == 3 and guard.last_look.segments == 4  # the window keeps the latest 8 // 2 segments


def test_after_the_switch_the_candidate_is_sampled_and_no_more_looks_are_made() -> None:
    settings = GuardSettings(confidence=0.9, window=400, period=200, segment=2, bound="student_t",
                             reward_low=0.0, reward_high=1.0)
    guard = SwitchGuard(np.array([0.5, 0.5]), lambda state: np.array([0.9, 0.1]), "better", settings)
    assert guard.probabilities(None) == pytest.approx([0.5, 0.5])
    rng = np.random.default_rng(1)
    tick = 0
    while not guard.switched and tick < 10_000:
        m = int(rng.random() < 0.5)
        guard.observe(tick, np.zeros(1), m, np.array([0.5, 0.5]), 1.0 if m == 0 else 0.0)
        tick += 1
    assert guard.switched and guard.last_look.bound > guard.last_look.trusted_value
    assert guard.probabilities(None) == pytest.approx([0.9, 0.1])
    looks = guard.looks
    assert guard.observe(tick, np.zeros(1), 0, np.array([0.5, 0.5]), 1.0) is None and guard.looks == looks


def _trial(candidate: np.ndarray, bound: str, seed: int, ticks: int) -> int | None:
    """Bandit: controller 0 pays Bernoulli(0.6), controller 1 Bernoulli(0.4); trusted (0.5, 0.5). The tick
    of the switch, None if it never came."""
    settings = GuardSettings(confidence=0.95, window=4000, period=500, segment=1, bound=bound,
                             reward_low=0.0, reward_high=1.0)
    guard = SwitchGuard(np.array([0.5, 0.5]), lambda state: candidate, "c", settings)
    rng = np.random.default_rng(seed)
    picks, pays = rng.random(ticks) < 0.5, rng.random(ticks)
    for tick in range(ticks):
        m = 0 if picks[tick] else 1
        look = guard.observe(tick, np.zeros(1), m, np.array([0.5, 0.5]), float(pays[tick] < (0.6 if m == 0 else 0.4)))
        if look is not None and look.switched:
            return tick
    return None


@pytest.mark.parametrize("bound", ["student_t", "empirical_bernstein"])
def test_a_worse_candidate_is_not_switched_in_and_a_better_one_is(bound: str) -> None:
    """20 trials of 6,000 ticks, segments of one tick (the bandit forgets at once). Candidate (0.7, 0.3)
    is worth 0.54 a tick, (0.3, 0.7) 0.46, the trusted mixture 0.5. Measured: the better one is switched
    in in 20 of 20 trials with student_t (median tick 499) and 18 of 20 with empirical_bernstein (median
    3,999); the worse one in 0 of 20 with either."""
    better = [_trial(np.array([0.7, 0.3]), bound, seed, 6000) for seed in range(20)]
    worse = [_trial(np.array([0.3, 0.7]), bound, seed, 6000) for seed in range(20)]
    assert sum(t is not None for t in better) >= 16
    assert sum(t is not None for t in worse) <= 1  # 5 % of 20
