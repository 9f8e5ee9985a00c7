"""MixerCore without ROS: per-controller timeouts, locks, fallback pairing and run-time controller changes."""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.acil_variants import build_acil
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
    picks = {core.on_timer(STATE, 1.0).command for _ in range(20)}
    assert picks == {"B"}, "a is past its 0.5 s, b within its own 2 s"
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


def test_lock_never_heard_is_engaged_with_a_timeout_and_released_without() -> None:
    core = timer_core(locks=["estop"], lock_timeout=0.2, fallback_controller="a")
    core.on_command("a", "A", 0.0)
    core.on_command("b", "B", 0.0)
    assert core.on_timer(STATE, 0.1).fallback
    core.on_lock("estop", False, 0.1)
    assert not core.locked(0.25) and core.locked(0.31), "silent past lock_timeout: engaged"
    core.on_lock("estop", True, 0.3)
    assert core.locked(0.3)
    untimed = timer_core(locks=["estop"], lock_timeout=0.0)
    assert not untimed.locked(100.0)


def test_locked_and_fallback_ticks_consume_their_reward_and_teach_nothing() -> None:
    core = MixerCore(
        ["a", "b"], Recording([0.5, 0.5], 2), command_timeout=1e9, locks=["estop"], fallback_controller="a"
    )
    core.on_lock("estop", True, 0.0)
    core.on_command("a", 0, 0.0)
    core.on_command("b", 1, 0.0)
    assert core.on_state(np.array([0.0]), 0.0, stamp=1).fallback
    core.on_lock("estop", False, 0.0)
    core.on_command("a", 0, 0.0)
    core.on_command("b", 1, 0.0)
    chosen = core.on_state(np.array([1.0]), 0.0, stamp=2)
    assert not chosen.fallback
    core.on_reward(-100.0)  # the locked tick's reward, late: must not slide onto tick 2
    core.on_reward(-2.0)
    core.on_state(np.array([2.0]), 0.0, stamp=3)
    assert [(c, r) for c, r, _ in core.learner.seen] == [(chosen.controller, -2.0)]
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
