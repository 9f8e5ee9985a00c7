"""NAC (robust defaults) on the 2-queue system enters the best mixture's band and holds it, fast.

Speed: over 10 seeds, the median of the steps until |pi - p*| < 0.05 holds from then to the end of
the run (evaluate.convergence.enter_and_hold; p* the exact best fixed mixture), from starts at
least 0.2 away from p*. Each bound is about 2x the median measured on this code (numbers below,
`.venv/bin/python -m pytest -s` prints them again); the main case, (0.4, 0.4) from pi = 0.8, is
held to the issue's 3,000 steps.

Quality: final backlog (mean over the last 20% of the run) against the best fixed mixture's. A
single seed's tail mean at rho = 0.8 has ~7% noise, so the comparison uses common random numbers:
the fixed mixture is run with the SAME seeds (QueueNetwork arrivals and the sampling uniforms
depend only on the seed), over the same window, and the ratio is of the means over RATIO_SEEDS.

Measured (robust defaults, seeds 0-9 for speed, 0-23 for the ratio):

| case | p* | start | median steps | bound | tail ratio | bound |
|---|---|---|---|---|---|---|
| (0.4, 0.4) | 0.5 | 0.8 | 2,350 | 3,000 | 1.010 | 1.02 |
| (0.4, 0.3) | 0.555 | 0.2 | 1,750 | 3,500 | 1.005 | 1.011 |
| (0.3, 0.45) | 0.420 | 0.8 | 2,100 | 4,200 | 1.002 | 1.01 |
| (0.35, 0.45) | 0.448 | 0.8 | 2,250 | 4,500 | 1.005 | 1.01 |
| (0.25, 0.5) | 0.366 | 0.8 | 3,200 | 6,400 | 0.998 | 1.01 |
| switch (0.25, 0.5) -> (0.5, 0.25) at 33,334 | 0.634 | 0.366 | 3,966 | 8,000 | 1.010 | 1.02 |
| LQF corner (0.35, 0.35), {serve 0, serve 1, LQF} | pi(LQF) = 1 | 1/3 | 6,900 | 14,000 | 1.024 | 1.047 |
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from improper_ros.core.acil_variants import build_acil
from improper_ros.core.baselines import FixedMixture
from improper_ros.envs.queues import QueueNetworkConfig, RatePhase
from improper_ros.experiments.paper.queue_experiment import best_fixed_two_queue, steps_to_band
from improper_ros.experiments.paper.queue_run import run_queue

TWO = ("serve:0", "serve:1")
SPEED_SEEDS = 10
RATIO_SEEDS = 24  # seeds 0..9 serve both checks


class PiecewiseFixed(FixedMixture):
    """The best fixed mixture of each rate phase: the fair reference across a switch."""

    def __init__(self, before: list[float], after: list[float], switch_at: int) -> None:
        super().__init__(before, len(before))
        self._before, self._after, self._switch_at = np.asarray(before), np.asarray(after), switch_at

    def probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        return self._before if self.steps < self._switch_at else self._after


def _robust(theta_init: list[float]):
    return lambda m, d: build_acil("nac", m, d, {"theta_init": theta_init})


def _tail(costs: np.ndarray) -> float:
    return float(costs[-len(costs) // 5:].mean())


def _evaluate(network, controllers, theta_init, steps, target, index, reference, after=0, ratio_seeds=RATIO_SEEDS):
    """(median steps to enter and hold the band over SPEED_SEEDS, learner/reference tail-backlog ratio)."""
    hits, learned, fixed = [], [], []
    for seed in range(max(SPEED_SEEDS, ratio_seeds)):
        run = run_queue(network, controllers, _robust(theta_init), steps, seed)
        if seed < SPEED_SEEDS:
            hit = steps_to_band(run, target, index=index, after=after)
            hits.append(math.inf if hit is None else hit)
        if seed < ratio_seeds:
            learned.append(_tail(run.costs))
            fixed.append(_tail(run_queue(network, controllers, reference, steps, seed).costs))
    median, ratio = float(np.median(hits)), float(np.mean(learned) / np.mean(fixed))
    print(f"median steps {median:.0f} (per seed {hits}), tail ratio {ratio:.4f}")
    return median, ratio


def _odds(p: float) -> list[float]:
    return [math.log(p / (1 - p)), 0.0]


def _two_queue_case(rates, start):
    best = best_fixed_two_queue(rates)
    assert best is not None and abs(start - best) >= 0.2, "a start at least 0.2 from p*"
    network = QueueNetworkConfig(rates=rates)
    return _evaluate(network, TWO, _odds(start), 20_000, best, 0, lambda m, d: FixedMixture([best, 1 - best], m))


def test_equal_rates_from_pi_0_8_enter_and_hold_the_even_split_within_3000_steps():
    median, ratio = _two_queue_case((0.4, 0.4), 0.8)
    assert median <= 3_000, f"median steps to enter and hold |pi - 0.5| < 0.05: {median}"
    assert ratio <= 1.02, f"tail backlog / best fixed = {ratio:.4f}"


def test_unequal_rates_from_pi_0_2_reach_and_hold_0_555():
    assert best_fixed_two_queue((0.4, 0.3)) == pytest.approx(0.555, abs=1e-3)
    median, ratio = _two_queue_case((0.4, 0.3), 0.2)
    assert median <= 3_500, f"median steps to enter and hold 0.555 +- 0.05: {median}"
    assert ratio <= 1.011, f"tail backlog / best fixed = {ratio:.4f}"


# Other rate pairs, not used for tuning: both queues need the mixture (lambda_i > 0 while serve:i alone
# leaves the other queue unserved), total load 0.75-0.8 (near critical, where an offset costs most), p* away
# from the naive lambda_0/(lambda_0+lambda_1) split, so a learner that just balances utilisations would fail.
@pytest.mark.parametrize(("rates", "bound"), [((0.3, 0.45), 4_200), ((0.35, 0.45), 4_500), ((0.25, 0.5), 6_400)])
def test_other_mixture_optimal_rates_reach_and_hold_the_best_mixture(rates, bound):
    median, ratio = _two_queue_case(rates, 0.8)
    assert median <= bound, f"{rates}: median steps to enter and hold p* +- 0.05: {median}"
    assert ratio <= 1.01, f"{rates}: tail backlog / best fixed = {ratio:.4f}"


def test_rate_switch_is_tracked_to_a_best_mixture_0_27_away():
    switch_at, steps = 33_334, 50_000
    before, after = best_fixed_two_queue((0.25, 0.5)), best_fixed_two_queue((0.5, 0.25))
    assert abs(after - before) >= 0.2, "the switch moves p* at least 0.2"
    network = QueueNetworkConfig(rates=(0.25, 0.5), rate_changes=(RatePhase(switch_at, (0.5, 0.25)),))
    reference = lambda m, d: PiecewiseFixed([before, 1 - before], [after, 1 - after], switch_at)  # noqa: E731
    median, ratio = _evaluate(network, TWO, _odds(before), steps, after, 0, reference, after=switch_at,
                              ratio_seeds=16)
    assert median <= 8_000, f"median steps after the switch to enter and hold {after:.3f} +- 0.05: {median}"
    assert ratio <= 1.02, f"tail backlog / best fixed after the switch = {ratio:.4f}"


def test_lqf_corner_is_found_and_held():
    network = QueueNetworkConfig(rates=(0.35, 0.35))
    controllers = ("serve:0", "serve:1", "lqf")
    # LQF is delay optimal here, so the best fixed mixture is the corner [0, 0, 1]; uniform starts 2/3 away
    median, ratio = _evaluate(network, controllers, [0.0, 0.0, 0.0], 40_000, 1.0, 2,
                              lambda m, d: FixedMixture([0.0, 0.0, 1.0], m), ratio_seeds=10)
    assert median <= 14_000, f"median steps to enter and hold pi(lqf) > 0.95: {median}"
    assert ratio <= 1.047, f"tail backlog / LQF alone = {ratio:.4f}"
