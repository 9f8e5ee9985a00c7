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
every seed within 80,000.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from improper_ros.core.baselines import FixedMixture
from improper_ros.core.decision_chain import DecisionChain, decision_discount
from improper_ros.core.learners import make_learner
from improper_ros.core.mixer_core import MixerCore
from improper_ros.core.pairing import Transition
from improper_ros.envs.queues import QueueNetwork, QueueNetworkConfig
from improper_ros.policies.queue_policies import make_queue_policy

GAMMA = 0.9
HOLD = 10
BAND = 0.05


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
        chosen.append(core.on_timer(np.zeros(1), tick * 0.01).command)
    runs = np.diff(np.flatnonzero(np.diff(np.array(chosen) == "A")))
    assert runs.size > 20 and runs.min() >= 4 and all(run % 4 == 0 for run in runs)
    assert core.counters.switches == np.count_nonzero(np.diff(np.array(chosen) == "A"))
    held = chosen[-1]
    other = "b" if held == "A" else "a"
    for tick in range(400, 460):  # the held controller falls silent mid-dwell: the other takes over at once
        core.on_command(other, other.upper(), tick * 0.01)
        last = core.on_timer(np.zeros(1), tick * 0.01)
    assert last.command == other.upper()


def run_queue_with_dwell(seed: int, hold_ticks: int, ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """(controller forwarded per tick, pi(serve0) after each tick) of the lock-step loop through MixerCore."""
    env = QueueNetwork(QueueNetworkConfig(rates=(0.4, 0.4)), seed=seed)
    policies = [make_queue_policy(spec, env.schedules) for spec in ("serve:0", "serve:1")]
    settings = {"discount": decision_discount(GAMMA, hold_ticks), "theta_init": [math.log(4.0), 0.0]}
    learner = make_learner("nac", 2, env.num_queues, settings)
    core = MixerCore(["serve0", "serve1"], learner, seed=seed, command_timeout=1e9, hold_ticks=hold_ticks,
                     discount=GAMMA)
    selected, pi = np.empty(ticks, dtype=int), np.empty(ticks)
    state = env.reset()
    for t in range(ticks):
        for name, policy in zip(core.controllers, policies, strict=True):
            core.on_command(name, policy(state), t * 1e-3)
        decision = core.on_state(np.asarray(state, dtype=float), t * 1e-3, stamp=t + 1)
        selected[t] = decision.controller
        reward, state = env.step(decision.command)
        core.on_reward(reward)
        pi[t] = learner.probabilities()[0]
    assert core.chain.cut == 0
    return selected, pi


def settled_at(pi: np.ndarray, target: float = 0.5) -> int | None:
    """The tick from which pi stays within BAND of target to the end; None if it is outside at the end."""
    outside = np.flatnonzero(np.abs(pi - target) >= BAND)
    if outside.size and outside[-1] == pi.size - 1:
        return None
    return 0 if outside.size == 0 else int(outside[-1] + 1)


@pytest.mark.slow
def test_queue_mixture_with_hold_ticks_10_enters_and_holds_the_band() -> None:
    settled = []
    for seed in range(5):
        selected, pi = run_queue_with_dwell(seed, HOLD, 100_000)
        runs = np.diff(np.flatnonzero(np.diff(selected) != 0))
        assert runs.min() >= HOLD, f"seed {seed}: a switch within {runs.min()} ticks"
        assert abs(pi[0] - 0.8) < 0.01
        settled.append(settled_at(pi))
    assert None not in settled, f"outside the band at the end: {settled}"
    assert max(settled) <= 80_000 and float(np.median(settled)) <= 45_000, settled
