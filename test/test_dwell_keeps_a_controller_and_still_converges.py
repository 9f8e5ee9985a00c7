"""Dwell (hold_ticks k): a sampled controller is kept k ticks, the learner sees the k-step decision
chain (reward sum_j gamma^j r_j, discount gamma^k), and the queue mixture still converges.

In-process, through MixerCore exactly as the node composes it (the learner's discount is
decision_discount(gamma, k), as MixerNode._settings gives it): the two-queue system at
(0.4, 0.4) with {serve:0, serve:1}, NAC with the package defaults, from pi(serve0) = 0.8.

Measured (`python -m pytest test/test_dwell_keeps_a_controller_and_still_converges.py`, seeds 0-4,
100,000 ticks): with k = 10 pi(serve0) entered |pi - 0.5| < 0.05 for good (stayed to the end) after
22,000, 25,000, 21,000, 40,000 and 17,000 ticks (1,700-4,000 decisions), median 22,000, with about
4,900 switches; with k = 1 (run_queue_with_dwell(seed, 1, 100_000)) after 6,600, 46,100, 6,000,
4,200 and 2,700 ticks, median 6,000, with about 49,700 switches. Bounds: the median within 45,000,
every seed within 80,000. Over more seeds and the spread after the first entry:
bench/dwell_convergence.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.baselines import FixedMixture
from improper_ros.core.decision_chain import DecisionChain, decision_discount
from improper_ros.core.mixer_core import MixerCore
from improper_ros.core.pairing import Transition
from improper_ros.experiments.paper.dwell_run import run_queue_with_dwell, settled_at

GAMMA = 0.9
HOLD = 10


def transition(tick: int, reward: float, done: bool = False) -> Transition:
    return Transition(np.array([float(tick)]), 1, np.array([0.5, 0.5]), reward, np.array([tick + 1.0]), tick, done)


def test_a_decision_is_its_ticks_discounted_sum() -> None:
    chain = DecisionChain(3, GAMMA)
    assert chain.push(transition(0, -1.0), 1, 0) == []
    assert chain.push(transition(1, -2.0), 1, 1) == []
    [decision] = chain.push(transition(2, -4.0), 1, 2)
    assert decision.reward == pytest.approx(-1.0 - GAMMA * 2.0 - GAMMA**2 * 4.0)
    assert decision.state.tolist() == [0.0] and decision.next_state.tolist() == [3.0] and decision.tick == 0
    assert decision_discount(GAMMA, 3) == pytest.approx(GAMMA**3)


def test_cut_decisions_are_dropped_and_an_episode_end_closes_one() -> None:
    chain = DecisionChain(3, GAMMA)
    chain.push(transition(0, -1.0), 1, 0)
    chain.push(transition(1, -1.0), 1, 1)
    assert chain.push(transition(2, -1.0), 2, 0) == [], "decision 1 lost its third tick: not a 3-step transition"
    assert chain.cut == 1
    assert chain.push(transition(4, -1.0), 2, 2) == [], "a gap in the ticks"
    chain.push(transition(5, -1.0), 3, 0)
    [ended] = chain.push(transition(6, -2.0, done=True), 3, 1)
    assert ended.done and ended.reward == pytest.approx(-1.0 - GAMMA * 2.0)
    assert DecisionChain(1).push(transition(0, -7.0), -1, -1)[0].reward == -7.0, "k = 1 is the tick chain"


def test_a_sampled_controller_is_kept_hold_ticks_and_a_stale_one_is_not() -> None:
    core = MixerCore(["a", "b"], FixedMixture([0.5, 0.5], 2), seed=3, command_timeout=0.5, lockstep=False,
                     hold_ticks=4)
    chosen = []
    for tick in range(400):
        core.on_command("a", "A", tick * 0.01)
        core.on_command("b", "B", tick * 0.01)
        chosen.append(core.controllers[core.on_timer(np.zeros(1), tick * 0.01).controller].upper())
    runs = np.diff(np.flatnonzero(np.diff(np.array(chosen) == "A")))
    assert runs.size > 20 and runs.min() >= 4 and all(run % 4 == 0 for run in runs)
    assert core.counters.switches == np.count_nonzero(np.diff(np.array(chosen) == "A"))
    held = chosen[-1]
    other = "b" if held == "A" else "a"
    for tick in range(400, 460):  # the held controller falls silent mid-dwell: the other takes over at once
        core.on_command(other, other.upper(), tick * 0.01)
        last = core.on_timer(np.zeros(1), tick * 0.01)
    assert core.controllers[last.controller] == other


@pytest.mark.slow
def test_queue_mixture_with_hold_ticks_10_enters_and_holds_the_band() -> None:
    settled = []
    for seed in range(5):
        run = run_queue_with_dwell(seed, HOLD, 100_000)
        selected, pi = run.selected, run.pi
        assert run.decisions_cut == 0
        runs = np.diff(np.flatnonzero(np.diff(selected) != 0))
        assert runs.min() >= HOLD, f"seed {seed}: a switch within {runs.min()} ticks"
        assert abs(pi[0] - 0.8) < 0.01
        settled.append(settled_at(pi))
    assert None not in settled, f"outside the band at the end: {settled}"
    assert max(settled) <= 80_000 and float(np.median(settled)) <= 45_000, settled
