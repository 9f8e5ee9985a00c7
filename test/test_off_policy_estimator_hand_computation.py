"""PDIS, WIS, ESS and the ratios of off_policy.estimate on arrays small enough to check by hand."""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.evaluate.off_policy import estimate, importance_ratios

# Two segments of L = 2 ticks, logged under (0.5, 0.5); candidate (0.25, 0.75), gamma = 0.5.
# rho = (0.5, 1.5 | 0.5, 0.5), cumulative w = (0.5, 0.75 | 0.5, 0.25).
PROBABILITIES = np.full((4, 2), 0.5)
SELECTED = np.array([0, 1, 0, 0])
REWARDS = np.array([1.0, 2.0, 3.0, 4.0])
CANDIDATE = [0.25, 0.75]


def _hand_example():
    return estimate(PROBABILITIES, SELECTED, REWARDS, CANDIDATE, segment_length=2, gamma=0.5, bootstrap=200)


def test_pdis_is_the_mean_of_discounted_weighted_segment_returns() -> None:
    # segment 0: 0.5*1 + 0.5*0.75*2 = 1.25; segment 1: 0.5*3 + 0.5*0.25*4 = 2.0
    assert _hand_example().pdis == pytest.approx((1.25 + 2.0) / 2)


def test_wis_normalises_the_cumulative_weights_at_each_step() -> None:
    # t=0: (0.5*1 + 0.5*3) / 1.0 = 2; t=1: (0.75*2 + 0.25*4) / 1.0 = 2.5
    assert _hand_example().wis == pytest.approx(2.0 + 0.5 * 2.5)


def test_ess_of_full_segment_and_discounted_weights() -> None:
    result = _hand_example()
    assert result.ess == pytest.approx(1.0**2 / (0.75**2 + 0.25**2))
    # u = (w_0 + 0.5 w_1) / 1.5 = (7/12, 5/12)
    assert result.discounted_ess == pytest.approx(144 / 74)
    assert result.mean_weight == pytest.approx(0.5)
    assert result.segments == 2
    assert result.truncation_bias_bound == pytest.approx(0.5**2 * 4.0 / 0.5)


def test_intervals_contain_the_estimates_and_repeat_with_the_seed() -> None:
    result = _hand_example()
    assert result.pdis_interval[0] <= result.pdis <= result.pdis_interval[1]
    assert result.wis_interval[0] <= result.wis <= result.wis_interval[1]
    assert _hand_example().pdis_interval == result.pdis_interval


def test_logging_mixture_as_candidate_gives_the_mean_discounted_segment_return() -> None:
    result = estimate(PROBABILITIES, SELECTED, REWARDS, [0.5, 0.5], segment_length=2, gamma=0.5)
    assert result.pdis == pytest.approx(((1 + 0.5 * 2) + (3 + 0.5 * 4)) / 2)
    assert result.wis == pytest.approx(result.pdis)
    assert result.ess == pytest.approx(2.0)


def test_ratios_use_the_probabilities_of_each_tick() -> None:
    probabilities = np.array([[0.2, 0.8], [0.6, 0.4]])
    ratios = importance_ratios(probabilities, np.array([1, 0]), np.array([0.5, 0.5]))
    np.testing.assert_allclose(ratios, [0.5 / 0.8, 0.5 / 0.6])


def test_stale_controller_renormalises_the_candidate_like_the_mixer_would() -> None:
    # controller 0 stale: the mixer logged (0, 1); the candidate mixer would also have forwarded controller 1
    probabilities = np.array([[0.0, 1.0], [0.5, 0.5]])
    ratios = importance_ratios(probabilities, np.array([1, 1]), np.array([0.25, 0.75]))
    np.testing.assert_allclose(ratios, [1.0, 1.5])
    three = importance_ratios(np.array([[0.0, 0.6, 0.4]]), np.array([2]), np.array([0.5, 0.25, 0.25]))
    np.testing.assert_allclose(three, [(0.25 / 0.5) / 0.4])


def test_segments_with_a_nan_row_and_the_trailing_partial_segment_are_dropped() -> None:
    probabilities = np.full((7, 2), 0.5)
    probabilities[2] = np.nan  # the controller set changed: this tick's probabilities are unknown
    rewards = np.array([1.0, 1.0, 9.0, 9.0, 2.0, 2.0, 5.0])
    result = estimate(probabilities, np.zeros(7, dtype=int), rewards, [0.5, 0.5], segment_length=2, gamma=1.0)
    assert result.segments == 2
    assert result.pdis == pytest.approx((2.0 + 4.0) / 2)


def test_far_candidate_warns_and_bad_inputs_raise() -> None:
    rng = np.random.default_rng(0)
    selected = rng.integers(0, 2, 4000)
    result = estimate(np.full((4000, 2), 0.5), selected, -np.ones(4000), [0.01, 0.99], segment_length=40)
    assert result.warning and "effective sample size" in result.warning
    with pytest.raises(ValueError, match="candidate needs 2"):
        estimate(PROBABILITIES, SELECTED, REWARDS, [1.0])
    with pytest.raises(ValueError, match="sum to 1"):
        estimate(PROBABILITIES, SELECTED, REWARDS, [0.5, 0.6])


def test_log_shorter_than_a_segment_gives_nan_and_says_why() -> None:
    result = estimate(PROBABILITIES, SELECTED, REWARDS, CANDIDATE, segment_length=10)
    assert result.segments == 0 and np.isnan(result.pdis)
    assert "no complete segment" in result.warning
