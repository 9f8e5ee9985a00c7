"""MixerCore with a switch guard: the trusted mixture is sampled until a look switches, then the
candidate; a candidate learner becomes the mixer's learner at the switch; held ticks reach neither
the learner nor the guard; the diagnostics' probabilities are the trusted mixture's while guarded."""

from __future__ import annotations

import numpy as np

from improper_ros.core.arbitration import Hold
from improper_ros.core.baselines import FixedMixture
from improper_ros.core.mixer_core import MixerCore
from improper_ros.core.switch_guard import GuardSettings, SwitchGuard
from improper_ros.envs.queues import QueueNetwork, QueueNetworkConfig
from improper_ros.policies.queue_policies import make_queue_policy

SETTINGS = GuardSettings(confidence=0.95, window=10_000, period=500, segment=50, bound="student_t",
                         reward_low=-100.0, reward_high=0.0)


def _run(core: MixerCore, ticks: int, seed: int = 0, held: set[int] | None = None) -> list[np.ndarray]:
    """Lock-step queue loop at (0.4, 0.4); the probabilities each tick's controller was drawn from."""
    env = QueueNetwork(QueueNetworkConfig(rates=(0.4, 0.4)), seed=seed)
    policies = [make_queue_policy(spec, env.schedules) for spec in ("serve:0", "serve:1")]
    override = Hold("overridden", "joystick")
    core.gate = lambda now: override if held and int(round(now * 1e3)) in held else None
    used = []
    state = env.reset()
    for t in range(ticks):
        for name, policy in zip(core.controllers, policies, strict=True):
            core.on_command(name, policy(state), t * 1e-3)
        decision = core.on_state(np.asarray(state, dtype=float), t * 1e-3, stamp=t + 1)
        action = decision.command if decision is not None else 0  # an override's command while held
        if decision is not None:
            used.append(decision.probs_used.copy())
        reward, state = env.step(action)
        core.on_reward(reward)
    return used


def test_the_trusted_mixture_runs_until_the_look_that_switches_then_the_candidate() -> None:
    """Trusted (0.55, 0.45) (mean backlog about 6.4), candidate (0.5, 0.5) (about 4.8). Measured on seed 0:
    the look at tick 5,499 switches (the eleventh); the looks before it keep the trusted mixture."""
    core = MixerCore(["serve0", "serve1"], FixedMixture([0.5, 0.5], 2), seed=0, command_timeout=1e9)
    core.set_guard(SwitchGuard(np.array([0.55, 0.45]), lambda s: core.learner.probabilities(s), "fixed", SETTINGS))
    looks = []
    core.on_guard_look = looks.append
    assert np.allclose(core.mixture(None), [0.55, 0.45])
    used = np.array(_run(core, 10_000))
    assert core.guard.switched and looks[-1].switched and not any(look.switched for look in looks[:-1])
    assert looks[-1].bound > looks[-1].trusted_value and all(x.bound <= x.trusted_value for x in looks[:-1])
    switch = looks[-1].tick
    assert 2_500 <= switch <= 8_000
    assert np.allclose(used[: switch + 1, 0], 0.55) and np.allclose(used[switch + 2:, 0], 0.5)
    assert np.allclose(core.mixture(None), [0.5, 0.5])


def test_at_the_switch_a_candidate_learner_becomes_the_mixers_learner() -> None:
    own, loaded = FixedMixture([0.55, 0.45], 2), FixedMixture([0.5, 0.5], 2)
    core = MixerCore(["serve0", "serve1"], own, seed=0, command_timeout=1e9)
    core.set_guard(SwitchGuard(np.array([0.55, 0.45]), loaded.probabilities, "loaded", SETTINGS), loaded)
    _run(core, 10_000)
    assert core.guard.switched and core.learner is loaded


def test_held_ticks_reach_neither_the_guard_nor_the_learner() -> None:
    """An override holds the mixture for ticks 100-199: the guard sees 100 fewer transitions, and the
    segment open at tick 100 is cut (a gap), so one segment fewer is complete by tick 499."""
    def guarded() -> MixerCore:
        core = MixerCore(["serve0", "serve1"], FixedMixture([0.5, 0.5], 2), seed=0, command_timeout=1e9)
        core.set_guard(SwitchGuard(np.array([0.55, 0.45]), lambda s: np.array([0.5, 0.5]), "c",
                                   GuardSettings(period=10**6, segment=50, window=10_000, reward_low=-100.0,
                                                 reward_high=0.0)))
        return core

    free, held = guarded(), guarded()
    _run(free, 500)
    _run(held, 500, held=set(range(100, 200)))
    assert free.guard._observed == 499 and len(free.guard._segments) == 9  # the last tick's reward is still due
    assert held.guard._observed == 399 and len(held.guard._segments) == 7
    assert held.counters.overridden_ticks == 100
    assert held.learner.steps == held.guard._observed
