"""MixerCore without ROS: a mixture that gives every fresh controller probability 0 forwards nothing, never raises.

Before, `restricted_probabilities` raised "no controller is available" out of the tick and the mixer
process exited: a one-hot or fixed mixture whose controller starts late, or a softmax that underflowed
(theta [0, -1e6, -1e6]: pi is exactly [1, 0, 0]) while controller 0 is stale. Now such a tick is silent
and counted (`zero_probability_ticks`), the mixture counts as having nothing fresh (so `mixer/active`
says idle and an input below it wins), and no transition reaches the learner. Each test sees the late
controller forwarded first, then reads the silence before it from what was recorded.
"""

from __future__ import annotations

import numpy as np

from improper_ros.core.arbitration import MIXTURE, Arbiter, Source
from improper_ros.core.baselines import FixedMixture
from improper_ros.core.learners import make_learner
from improper_ros.core.mixer_core import MixerCore

TICK = 0.05
STATE = np.array([0.5])


def counting(learner):
    """The learner, with a count of the transitions it was given."""
    learner.observed = 0
    observe = learner.observe

    def counted(*args, **kwargs):
        learner.observed += 1
        return observe(*args, **kwargs)

    learner.observe = counted
    return learner


def run_timer(core: MixerCore, late: str, start_tick: int, ticks: range) -> list[tuple[int, str, bool]]:
    """Controllers publish every tick (the late one from start_tick on), a reward per tick; returns every
    message the core forwarded as (tick, command, decided at the tick rather than on arrival)."""
    out = []
    for tick in ticks:
        now = tick * TICK
        for name in core.controllers:
            if name != late or tick >= start_tick:
                decision = core.on_command(name, name.upper(), now - 0.01)
                if decision is not None and decision.command is not None:
                    out.append((tick, decision.command, False))
        decision = core.on_timer(STATE, now)
        if decision is not None and decision.command is not None:
            out.append((tick, decision.command, True))
        core.on_reward(-1.0)
    return out


def test_an_underflowing_softmax_with_its_controller_stale_is_silent_then_forwards_it() -> None:
    learner = counting(make_learner("nac", 3, 1, {"theta_init": [0.0, -1e6, -1e6]}))
    assert learner.probabilities().tolist() == [1.0, 0.0, 0.0], "the softmax underflowed"
    core = MixerCore(["a", "b", "c"], learner, command_timeout=0.2, lockstep=False)
    out = run_timer(core, "a", start_tick=40, ticks=range(40))
    silent = (core.counters.zero_probability_ticks, core.counters.silent_ticks, learner.observed)
    idle = core.has_fresh_controller(39 * TICK)
    out += run_timer(core, "a", start_tick=40, ticks=range(40, 80))

    assert out and {command for _, command, _ in out} == {"A"}, "a is forwarded once it speaks"
    assert core.has_fresh_controller(79 * TICK) and learner.observed > 30
    assert [tick for tick, *_ in out if tick < 40] == [], "nothing of b or c went out while a was silent"
    assert silent == (40, 40, 0), "40 silent ticks, counted, none learned from"
    assert not idle, "the mixture had nothing to forward: mixer/active says idle"
    assert core.counters.stale_forwarded == 0


def test_a_one_hot_lock_step_mixture_waits_out_its_late_controller_without_raising() -> None:
    """Lock-step: the never-heard controller is chosen, misses its deadline, and the others (probability 0)
    cannot answer for it: the state goes unanswered; the next states too, until it speaks (at state 30,
    after that state's tick: stale until it speaks, it rejoins from state 31 on)."""
    core = MixerCore(["a", "b"], counting(FixedMixture([1.0, 0.0], 2)), command_timeout=0.1, lockstep=True)
    out: list[tuple[int, str]] = []
    for step in range(60):
        now = step * 0.2
        decision = core.on_state(STATE, now, stamp=step)
        for name in ("b", "a") if step >= 30 else ("b",):
            decision = decision or core.on_command(name, f"{name.upper()}{step}", now + 0.01)
        decision = decision or core.poll(now + 0.105)  # past a's deadline, b still fresh
        if decision is not None:
            out.append((step, decision.command))
            core.on_reward(-1.0)  # the simulator steps on the command
    assert out[0] == (31, "A31") and len(out) == 29 and all(c.startswith("A") for _, c in out)
    assert core.counters.zero_probability_ticks == 31 and core.learner.observed == 28
    assert core.counters.stale_forwarded == 0


def test_probabilities_that_are_not_finite_are_counted_and_forward_nothing() -> None:
    class Diverged(FixedMixture):
        def probabilities(self, state=None):
            return np.array([np.nan, np.nan])

    core = MixerCore(["a", "b"], Diverged([0.5, 0.5], 2), lockstep=False)
    out = run_timer(core, "", start_tick=0, ticks=range(10))
    assert out == [] and core.counters.invalid_probability_ticks == 10
    assert not core.has_fresh_controller(9 * TICK)


def test_an_input_below_the_mixture_drives_until_the_one_hot_controller_speaks() -> None:
    arbiter = Arbiter([Source("fallback", "fallback", 0.0, 1)], [], mixture_priority=10)
    core = MixerCore(["a", "b"], FixedMixture([1.0, 0.0], 2), command_timeout=0.2, lockstep=False)
    core.gate = lambda now: arbiter.mixture_hold(now, core.has_fresh_controller(now))
    winners = []
    for tick in range(20):
        now = tick * TICK
        core.on_command("b", "B", now)
        if tick >= 10:
            core.on_command("a", "A", now)
        core.on_timer(STATE, now)
        winners.append(arbiter.winner(now, core.has_fresh_controller(now)))
    assert winners[10:] == [MIXTURE] * 10
    assert winners[:10] == ["fallback"] * 10
