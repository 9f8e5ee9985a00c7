"""The lower confidence bounds of core/confidence_bounds.py against numbers worked out by hand, and
their coverage on draws of known mean (a flipped sign or a dropped term fails one of these)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from improper_ros.core.confidence_bounds import (
    choose_truncation,
    empirical_bernstein_lower,
    look_delta,
    student_t_lower,
    truncated_lower,
)


def test_empirical_bernstein_on_three_samples() -> None:
    # mean 0.4, Var_n 0.04, ln(2/0.1) = 2.995732: 0.4 - sqrt(2 * 2.995732 * 0.04 / 3) - 7 * 2.995732 / 6
    assert empirical_bernstein_lower([0.2, 0.4, 0.6], 1.0, 0.1) == pytest.approx(0.4 - 0.282641 - 3.495021, abs=1e-6)


def test_empirical_bernstein_on_a_thousand_samples_is_close_below_the_mean() -> None:
    # 500 x 0.5, 500 x 0.7: mean 0.6, Var_n 0.01001, ln 40 = 3.688879; 0.6 - 0.0085937 - 0.0086160
    values = [0.5] * 500 + [0.7] * 500
    assert empirical_bernstein_lower(values, 1.0, 0.05) == pytest.approx(0.5827903, abs=1e-6)


def test_a_wider_range_costs_only_the_range_term() -> None:
    values = [0.5] * 500 + [0.7] * 500
    narrow, wide = empirical_bernstein_lower(values, 1.0, 0.05), empirical_bernstein_lower(values, 2.0, 0.05)
    assert narrow - wide == pytest.approx(7 * math.log(40) / (3 * 999), rel=1e-9)


def test_truncation_clips_then_shifts_back() -> None:
    # [-0.5, 0, 3, 10] truncated at 2 and shifted by 1: [0.5, 1, 3, 3] in [0, 3]; mean 1.875, Var_n 1.729167,
    # ln 10 = 2.302585: 1.875 - sqrt(2 * 2.302585 * 1.729167 / 4) - 7 * 3 * 2.302585 / 9, minus the shift 1
    assert truncated_lower([-0.5, 0.0, 3.0, 10.0], 2.0, 0.2, shift=1.0) == pytest.approx(
        1.875 - 1.410949 - 5.372699 - 1.0, abs=1e-5)


def test_student_t_on_four_samples() -> None:
    # mean 2.5, s 1.290994, t_{0.95, 3} = 2.353363
    assert student_t_lower([1.0, 2.0, 3.0, 4.0], 0.05) == pytest.approx(2.5 - 2.353363 * 1.290994 / 2, abs=1e-6)


def test_too_few_samples_vouch_for_nothing() -> None:
    assert empirical_bernstein_lower([0.5], 1.0, 0.05) == -math.inf
    assert student_t_lower([0.5], 0.05) == -math.inf
    assert choose_truncation([0.1, 0.2, 0.3], 0.05, shift=1.0)[1] == -math.inf


def test_samples_outside_the_stated_range_are_refused() -> None:
    with pytest.raises(ValueError, match=r"\[0, 1.0\]"):
        empirical_bernstein_lower([0.5, 1.5], 1.0, 0.05)
    with pytest.raises(ValueError, match="at least -1.0"):
        truncated_lower([-2.0, 0.0], 2.0, 0.05, shift=1.0)
    with pytest.raises(ValueError, match="finite"):
        student_t_lower([0.5, math.nan], 0.05)


def test_truncation_is_chosen_on_every_third_sample_and_the_bound_computed_on_the_others() -> None:
    rng = np.random.default_rng(3)
    values = rng.exponential(0.3, size=300) - 0.2
    c, bound = choose_truncation(values, 0.05, shift=1.0)
    rest = np.delete(values, np.arange(0, 300, 3))
    assert bound == pytest.approx(truncated_lower(rest, c, 0.05, shift=1.0))
    changed = values.copy()
    changed[1] += 50.0  # not a choosing sample: c stays, the bound moves
    c_changed, bound_changed = choose_truncation(changed, 0.05, shift=1.0)
    assert c_changed == c and bound_changed != bound


def test_look_deltas_sum_to_delta() -> None:
    assert look_delta(0.05, 1) == pytest.approx(0.025)
    assert look_delta(0.05, 2) == pytest.approx(0.05 / 6)
    assert sum(look_delta(0.05, k) for k in range(1, 1001)) == pytest.approx(0.05 * (1 - 1 / 1001))


def test_the_bounds_hold_on_draws_of_known_mean() -> None:
    """Beta(0.5, 3) draws (mean 1/7, skewed), 2,000 samples of 40 at delta 0.1. Measured: the
    empirical Bernstein bound is above the mean in 0 of 2,000, Student's t in 7.3 %: at most delta
    for the first, about delta for the approximate second, and both bounds are below their means."""
    rng = np.random.default_rng(0)
    draws = rng.beta(0.5, 3.0, size=(2000, 40))
    mean = 1 / 7
    bernstein = np.array([empirical_bernstein_lower(row, 1.0, 0.1) for row in draws])
    t_bounds = np.array([student_t_lower(row, 0.1) for row in draws])
    assert np.mean(bernstein > mean) <= 0.1
    assert 0.04 <= np.mean(t_bounds > mean) <= 0.14
    assert np.mean(bernstein) < np.mean(t_bounds) < mean
