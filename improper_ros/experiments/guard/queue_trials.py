"""The guarded switch on the two queues, in process through MixerCore (the mixer node's core), lock-step.

The trusted mixture runs {serve:0, serve:1} at (0.4, 0.4); the candidate is a fixed mixture (the
mixer's own `fixed` learner, as `guard_candidate: ""` with algorithm fixed gives it). A trial
runs until the guard switches or `ticks` ticks have passed, and says at which tick it switched.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from improper_ros.core.baselines import FixedMixture
from improper_ros.core.mixer_core import MixerCore
from improper_ros.core.switch_guard import GuardLook, GuardSettings, SwitchGuard
from improper_ros.envs.queues import QueueNetwork, QueueNetworkConfig
from improper_ros.policies.queue_policies import make_queue_policy


@dataclass
class GuardTrial:
    switched_at: int | None  # tick of the look that switched, None: never within the trial
    looks: list[GuardLook]
    probs_used: np.ndarray  # pi(serve0) each tick's controller was drawn from


def queue_guard_trial(trusted: Sequence[float], candidate: Sequence[float], settings: GuardSettings, seed: int,
                      ticks: int, rates: tuple[float, float] = (0.4, 0.4), after: int = 0) -> GuardTrial:
    """One trial; `after` ticks more are run past the switch (their probabilities show the candidate running)."""
    env = QueueNetwork(QueueNetworkConfig(rates=rates), seed=seed)
    policies = [make_queue_policy(spec, env.schedules) for spec in ("serve:0", "serve:1")]
    core = MixerCore(["serve0", "serve1"], FixedMixture(list(candidate), 2), seed=seed, command_timeout=1e9)
    core.set_guard(SwitchGuard(np.asarray(trusted, dtype=float), lambda state: core.learner.probabilities(state),
                               f"fixed {list(candidate)}", settings))
    looks: list[GuardLook] = []
    core.on_guard_look = looks.append
    used: list[float] = []
    switched_at, end = None, ticks
    state = env.reset()
    t = 0
    while t < end:
        for name, policy in zip(core.controllers, policies, strict=True):
            core.on_command(name, policy(state), t * 1e-3)
        decision = core.on_state(np.asarray(state, dtype=float), t * 1e-3, stamp=t + 1)
        used.append(float(decision.probs_used[0]))
        reward, state = env.step(decision.command)
        core.on_reward(reward)
        if switched_at is None and core.guard.switched:
            switched_at, end = t, min(ticks, t + 1 + after)
        t += 1
    return GuardTrial(switched_at, looks, np.asarray(used))


def queue_value(probabilities: Sequence[float], ticks: int, seed: int, rates: tuple[float, float] = (0.4, 0.4),
                warmup: int = 0) -> float:
    """The fixed mixture's mean reward per tick over `ticks` ticks after `warmup` (its true value, for benches)."""
    env = QueueNetwork(QueueNetworkConfig(rates=rates), seed=seed)
    policies = [make_queue_policy(spec, env.schedules) for spec in ("serve:0", "serve:1")]
    rng = np.random.default_rng(seed)
    draws = rng.choice(len(policies), size=warmup + ticks, p=np.asarray(probabilities, dtype=float))
    state, total = env.reset(), 0.0
    for t, m in enumerate(draws):
        reward, state = env.step(policies[m](state))
        total += reward if t >= warmup else 0.0
    return total / ticks
