"""MixerCore without ROS: per-controller timeouts, the arbitration gate (overrides, locks) and pairing under it,
run-time controller changes."""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.acil_variants import build_acil
from improper_ros.core.arbitration import MIXTURE, Arbiter, Hold, Source
from improper_ros.core.baselines import FixedMixture
from improper_ros.core.mixer_core import MixerCore, carry_over_theta

STATE = np.array([1.0, 2.0])


class Recording(FixedMixture):
    def __init__(self, probabilities, num_controllers):
        super().__init__(probabilities, num_controllers)
        self.seen: list[tuple] = []

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False):
        self.seen.append((controller, reward, None if probs_used is None else list(probs_used)))


def timer_core(**kwargs) -> MixerCore:
    return MixerCore(["a", "b"], Recording([0.5, 0.5], 2), lockstep=False, command_timeout=0.5, **kwargs)


def test_per_controller_timeout_overrides_command_timeout() -> None:
    core = timer_core(controller_timeouts={"b": 2.0})
    core.on_command("a", "A", 0.0)
    core.on_command("b", "B", 0.0)
    assert [core.timeout(0), core.timeout(1)] == [0.5, 2.0]
    picks = {core.controllers[core.on_timer(STATE, 1.0).controller] for _ in range(20)}
    assert picks == {"b"}, "a is past its 0.5 s, b within its own 2 s"
    assert core.counters.stale_ticks == {"a": 20}
    assert core.on_timer(STATE, 2.5) is None and core.counters.stale_forwarded == 0


def test_stale_controller_is_sampled_never_and_renormalised_probabilities_are_learned() -> None:
    core = timer_core()
    core.on_command("a", "A", 0.0)
    core.on_command("b", "B", 0.9)
    decision = core.on_timer(STATE, 1.0)
    assert decision.command == "B" and list(decision.probs_used) == [0.0, 1.0]
    core.on_reward(-1.0)
    core.on_command("b", "B", 1.0)
    core.on_timer(STATE, 1.0)
    assert core.learner.seen == [(1, -1.0, [0.0, 1.0])]


class Gate:
    """A stand-in for the arbitration: holds the mixture off while `hold` is set."""

    def __init__(self) -> None:
        self.hold: Hold | None = None

    def __call__(self, now: float) -> Hold | None:
        return self.hold


def test_held_ticks_forward_nothing_and_override_steps_teach_nothing() -> None:
    gate = Gate()
    core = MixerCore(["a", "b"], Recording([0.5, 0.5], 2), command_timeout=1e9, gate=gate)
    gate.hold = Hold("overridden", "teleop")
    core.on_command("a", 0, 0.0)
    core.on_command("b", 1, 0.0)
    assert core.on_state(np.array([0.0]), 0.0, stamp=1) is None, "overridden: the mixture forwards nothing"
    core.on_override_forward(0.0)  # the node forwarded teleop's message: the simulator steps on it
    assert core.poll(0.1) is None, "still held"
    gate.hold = None
    core.on_command("a", 0, 0.1)
    core.on_command("b", 1, 0.1)
    chosen = core.on_state(np.array([1.0]), 0.1, stamp=2)
    assert chosen is not None
    core.on_reward(-100.0)  # the override step's reward, late: must not slide onto tick 2
    core.on_reward(-2.0)
    core.on_state(np.array([2.0]), 0.2, stamp=3)
    assert [(c, r) for c, r, _ in core.learner.seen] == [(chosen.controller, -2.0)]
    assert core.assembler.discarded == 1
    assert core.counters.overridden_ticks == 1 and core.counters.override_steps == 1


def test_a_tick_left_unanswered_by_the_hold_is_decided_when_the_hold_ends() -> None:
    gate = Gate()
    gate.hold = Hold("masked", "estop")
    core = MixerCore(["a", "b"], Recording([0.5, 0.5], 2), command_timeout=1e9, gate=gate)
    core.on_command("a", 0, 0.0)
    core.on_command("b", 1, 0.0)
    assert core.on_state(np.array([0.0]), 0.0, stamp=1) is None
    assert core.counters.masked_ticks == 1 and str(core.held) == "masked by estop"
    gate.hold = None
    resumed = core.poll(0.5)
    assert resumed is not None and resumed.tick == 0, "lock-step would stall without this decision"
    assert core.poll(0.6) is None, "decided once"


def test_nothing_is_learned_while_held_even_from_earlier_ticks() -> None:
    gate = Gate()
    core = MixerCore(["a", "b"], Recording([0.5, 0.5], 2), command_timeout=1e9, gate=gate)
    core.on_command("a", 0, 0.0)
    core.on_command("b", 1, 0.0)
    assert core.on_state(np.array([0.0]), 0.0, stamp=1) is not None
    core.on_reward(-1.0)
    gate.hold = Hold("overridden", "teleop")
    core.on_override_forward(0.0)
    core.on_state(np.array([1.0]), 0.1, stamp=2)  # completes tick 0's transition: held, so not learned
    assert core.learner.seen == [] and core.counters.unlearned == 1


def test_timer_ticks_held_consume_their_reward() -> None:
    gate = Gate()
    core = timer_core(gate=gate)
    core.on_command("a", "A", 0.0)
    core.on_command("b", "B", 0.0)
    gate.hold = Hold("overridden", "joy")
    assert core.on_timer(STATE, 0.1) is None
    core.on_reward(-9.0)  # received during the held tick: its own, never learned
    gate.hold = None
    decision = core.on_timer(STATE, 0.2)
    core.on_reward(-1.0)
    core.on_timer(STATE, 0.3)
    assert [(c, r) for c, r, _ in core.learner.seen] == [(decision.controller, -1.0)]
    assert core.assembler.discarded == 1


def test_carry_over_keeps_kept_weights_and_starts_newcomers_at_their_mean() -> None:
    theta = np.array([1.0, -1.0, 3.0])
    assert carry_over_theta(theta, ["a", "b", "c"], ["c", "a", "d"]) == [3.0, 1.0, 2.0]
    assert carry_over_theta(theta, ["a", "b", "c"], ["x"]) == [0.0]


def test_set_controllers_resizes_the_learner_keeping_theta_and_critic() -> None:
    learner = build_acil("nac", 2, 2, {"theta_init": [0.5, -0.5]})
    critic = np.arange(learner.critic_weights().size, dtype=float)
    learner.set_critic_weights(critic)
    core = MixerCore(["a", "b"], learner, command_timeout=1e9)
    core.on_command("a", 0, 0.0)
    core.set_controllers(["a", "b", "c"])
    assert core.controllers == ["a", "b", "c"]
    np.testing.assert_allclose(core.learner.theta, [0.5, -0.5, 0.0])
    np.testing.assert_array_equal(core.learner.critic_weights(), critic)
    assert core.learner.probabilities().shape == (3,)
    assert core.buffers[0].last_received == 0.0, "a kept controller keeps its freshness"
    core.set_controllers(["c", "a"])
    np.testing.assert_allclose(core.learner.theta, [0.0, 0.5])
    with pytest.raises(ValueError):
        core.set_controllers([])


def test_an_input_below_the_mixture_takes_over_when_every_controller_is_stale() -> None:
    """The replacement of fallback_controller: a twist_mux input under mixture_priority."""
    arbiter = Arbiter([Source("stop", "controllers/stop/command", 0.5, 5)], [], mixture_priority=10)
    core = timer_core()
    core.gate = lambda now: arbiter.mixture_hold(now, core.has_fresh_controller(now))
    arbiter.on_input("stop", 0.0)
    core.on_command("a", "A", 0.0)
    assert arbiter.winner(0.1, core.has_fresh_controller(0.1)) == MIXTURE
    assert core.on_timer(STATE, 0.1).command == "A"
    arbiter.on_input("stop", 0.9)
    assert not core.has_fresh_controller(0.9), "a: silent for more than command_timeout; b: never heard"
    assert arbiter.on_input("stop", 0.9, core.has_fresh_controller(0.9)), "the stop input's messages go out"
    assert core.on_timer(STATE, 0.95) is None and str(core.held) == "overridden by stop"
