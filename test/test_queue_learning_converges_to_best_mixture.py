"""NAC (robust defaults) on the 2-queue system finds the best mixture fast and holds it tightly.

Speed: median over 10 seeds of the steps until |pi - p*| < 0.05 (p* the exact
best fixed mixture), <= 3,000 (30,000 for the 3-controller LQF corner).

Quality: final backlog (mean over the last 20% of the run) <= 1.03 x the best
fixed mixture's. A single seed's tail mean at rho = 0.8 has ~7% noise, so the
comparison uses common random numbers: the fixed mixture is run with the SAME
seeds (QueueNetwork arrivals and the sampling uniforms depend only on the seed),
over the same window, and the ratio is of the means over RATIO_SEEDS seeds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.baselines import FixedMixture
from improper_ros.envs.queues import QueueNetworkConfig, RatePhase
from improper_ros.experiments.paper.queue_experiment import best_fixed_two_queue, steps_to_within
from improper_ros.experiments.paper.queue_run import run_queue

TWO = ("serve:0", "serve:1")
SPEED_SEEDS = 10
RATIO_SEEDS = 24  # seeds 0..9 serve both checks
TARGET_RATIO = 1.03


class PiecewiseFixed(FixedMixture):
    """The best fixed mixture of each rate phase: the fair reference across a switch."""

    def __init__(self, before: list[float], after: list[float], switch_at: int) -> None:
        super().__init__(before, len(before))
        self._before, self._after, self._switch_at = np.asarray(before), np.asarray(after), switch_at

    def probabilities(self) -> np.ndarray:
        return self._before if self.steps < self._switch_at else self._after


def _nac(theta_init: list[float]):
    return lambda m, d: ACIL(ACILConfig(theta_init=theta_init), m, d)


def _tail(backlog: np.ndarray) -> float:
    return float(backlog[-len(backlog) // 5:].mean())


def _evaluate(network, controllers, theta_init, steps, target, index, reference, after=0, ratio_seeds=RATIO_SEEDS):
    """(median steps to within 0.05 over SPEED_SEEDS, learner/reference tail-backlog ratio over ratio_seeds)."""
    hits, learned, fixed = [], [], []
    for seed in range(max(SPEED_SEEDS, ratio_seeds)):
        run = run_queue(network, controllers, _nac(theta_init), steps, seed)
        if seed < SPEED_SEEDS:
            hit = steps_to_within(run, target, index=index, after=after)
            hits.append(math.inf if hit is None else hit)
        if seed < ratio_seeds:
            learned.append(_tail(run.backlog))
            fixed.append(_tail(run_queue(network, controllers, reference, steps, seed).backlog))
    return float(np.median(hits)), float(np.mean(learned) / np.mean(fixed))


def _two_queue_case(rates, theta_init):
    best = best_fixed_two_queue(rates)
    assert best is not None
    network = QueueNetworkConfig(rates=rates)
    return _evaluate(network, TWO, theta_init, 20_000, best, 0, lambda m, d: FixedMixture([best, 1 - best], m))


def test_equal_rates_from_skewed_start_reaches_even_split():
    median, ratio = _two_queue_case((0.4, 0.4), [math.log(0.7 / 0.3), 0.0])  # pi(K1) = 0.7
    assert median <= 3_000, f"median steps to |pi-0.5|<0.05: {median}"
    assert ratio <= TARGET_RATIO, f"tail backlog / best fixed = {ratio:.4f}"


def test_unequal_rates_reach_best_mixture():
    assert best_fixed_two_queue((0.4, 0.3)) == pytest.approx(0.555, abs=1e-3)
    median, ratio = _two_queue_case((0.4, 0.3), [0.0, 0.0])
    assert median <= 3_000, f"median steps to within 0.05 of 0.555: {median}"
    assert ratio <= TARGET_RATIO, f"tail backlog / best fixed = {ratio:.4f}"


# Other rate pairs, not used for tuning: both queues need the mixture (lambda_i > 0
# while serve:i alone leaves the other queue unserved), total load 0.75-0.8 (near
# critical, where an offset costs most), best p* on both sides of 0.5 and away from
# the naive lambda_0/(lambda_0+lambda_1) split, so a learner that just balances
# utilisations would fail them.
@pytest.mark.parametrize("rates", [(0.3, 0.45), (0.35, 0.45), (0.25, 0.5)])
def test_other_mixture_optimal_rates_reach_best_mixture(rates):
    median, ratio = _two_queue_case(rates, [0.0, 0.0])
    assert median <= 3_000, f"{rates}: median steps to within 0.05 of p*: {median}"
    assert ratio <= TARGET_RATIO, f"{rates}: tail backlog / best fixed = {ratio:.4f}"


def test_rate_switch_is_tracked():
    switch_at, steps = 33_334, 50_000
    before, after = best_fixed_two_queue((0.4, 0.3)), best_fixed_two_queue((0.3, 0.4))
    assert after == pytest.approx(0.445, abs=1e-3)
    network = QueueNetworkConfig(rates=(0.4, 0.3), rate_changes=(RatePhase(switch_at, (0.3, 0.4)),))
    reference = lambda m, d: PiecewiseFixed([before, 1 - before], [after, 1 - after], switch_at)  # noqa: E731
    median, ratio = _evaluate(network, TWO, [0.0, 0.0], steps, after, 0, reference, after=switch_at, ratio_seeds=16)
    assert median <= 3_000, f"median steps after the switch to within 0.05 of 0.445: {median}"
    assert ratio <= TARGET_RATIO, f"tail backlog / best fixed after the switch = {ratio:.4f}"


def test_lqf_corner_is_found():
    network = QueueNetworkConfig(rates=(0.35, 0.35))
    controllers = ("serve:0", "serve:1", "lqf")
    # LQF is delay optimal here, so the best fixed mixture is the corner [0, 0, 1]
    median, ratio = _evaluate(network, controllers, [0.0, 0.0, 0.0], 40_000, 1.0, 2,
                              lambda m, d: FixedMixture([0.0, 0.0, 1.0], m), ratio_seeds=10)
    assert median <= 30_000, f"median steps to pi(lqf) >= 0.95: {median}"
    assert ratio <= TARGET_RATIO, f"tail backlog / LQF alone = {ratio:.4f}"
