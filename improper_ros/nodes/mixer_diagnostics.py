"""What the mixer reports: the /diagnostics status and the mixer/learning vector.

Counter keys are cumulative numbers, so the evaluation report can take the
largest value of every key mentioning "stale" or "rejected" as the run total:
`stale_forwarded` (must stay 0), `stale_<name>` (ticks that controller was
excluded as stale), `rejected_state|reward|command`. `mixture` says whether
the mixture is forwarding, or who holds it off ("overridden by teleop",
"masked by e_stop") and so why nothing is being learned.

`silent_ticks` counts ticks that forwarded nothing; of them
`zero_probability_ticks` had fresh controllers that pi gave no probability
(a one-hot mixture's controller late or stale, an underflowed softmax) and
`invalid_probability_ticks` a pi that was not finite. `messages_forwarded`
counts commands the mixture put out (timer mode, on_arrival: every message of
the chosen controller; `forwarded` counts decisions). `callback_errors` and
`callback_error_<name>` count exceptions the callback guard caught
(nodes/mixer_guard.py; any is a bug to report).

Timer mode adds how rewards meet ticks (core/tick_window.py):
`reward_aggregation`, `ticks_without_reward` (ticks that took the held
reward, or had none), `rewards_after_done` (the next episode's rewards in a
terminal tick's window), `forwarding`, and the latest tick handed to learning, as its window on
the node's clock and its reward (`last_learned_window`, `last_learned_reward`; the tick's own
reward, before a dwell's decision sums it).

Freshness shown next to the ages it is judged by. In timer mode a controller
is fresh while its age is within its timeout. In lock-step the mixer's own
rule applies while states arrive (controllers answer each state, so silence
between states is no fault); once no valid state came for `state_timeout`
seconds the status warns "no state for N s", and a controller silent for
longer than its timeout shows stale: a stopped simulator no longer leaves
every controller "fresh" beside an age far past its timeout.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from improper_ros.core.mixer_core import MixerCore

STATUS_NAME = "improper_ros: mixer"  # the name of the mixer's DiagnosticStatus


def learning_vector(core: MixerCore) -> tuple[list[float], list[str]]:
    """theta per controller (a contextual Theta: its row theta_<name>_<j> per feature j), TD-error scale,
    critic norm, learner steps and ticks, with labels."""
    learner = core.learner
    stats = learner.stats()
    values = [
        *learner.theta,
        stats.get("td_error_scale", 0.0),
        stats.get("critic_norm", 0.0),
        stats.get("steps", 0.0),
        float(core.counters.ticks),
    ]
    per_controller = learner.theta.size // len(core.controllers)
    names = [f"theta_{n}" if per_controller == 1 else f"theta_{n}_{j}" for n in core.controllers
             for j in range(per_controller)]
    labels = [*names, "td_error_scale", "critic_norm", "steps", "ticks"]
    return values, labels


def mixer_status(
    core: MixerCore,
    now: float,
    rejected: Mapping[str, int],
    extra: Mapping[str, Any],
    name: str,
    state_silence: float = 0.0,
    state_timeout: float = math.inf,
) -> DiagnosticStatus:
    """One DiagnosticStatus: ERROR on a guard violation or a non-finite learner, WARN when degraded.

    state_silence: seconds since the latest valid state (or since start when none came yet).
    """
    status = DiagnosticStatus(name=STATUS_NAME, hardware_id=name)
    values: dict[str, Any] = {f"rejected_{k}": v for k, v in rejected.items()}
    c = core.counters
    values.update(stale_forwarded=c.stale_forwarded, **extra)
    problems: list[str] = []
    level = DiagnosticStatus.OK
    no_state = state_silence > state_timeout
    values.update(state_age=f"{state_silence:.3f}", state_timeout=state_timeout)
    if no_state:
        problems.append(f"no state for {state_silence:.1f} s")
    if "lifecycle" in extra:
        problems.append(str(extra["lifecycle"]))
    for i, controller in enumerate(core.controllers):
        received = core.buffers[i].last_received
        age = None if received is None else max(now - received, 0.0)
        fresh = core.is_fresh(i, now) and not (no_state and age is not None and age > core.timeout(i))
        values[f"fresh_{controller}"] = fresh
        values[f"stale_{controller}"] = c.stale_ticks.get(controller, 0)
        values[f"age_{controller}"] = "never" if age is None else f"{age:.3f}"
        values[f"timeout_{controller}"] = core.timeout(i)
        if not fresh:
            problems.append(f"stale: {controller}")
    held = core.hold(now)
    values.update(
        mixture="forwarding" if held is None else str(held),
        overridden_ticks=c.overridden_ticks,
        masked_ticks=c.masked_ticks,
        override_steps=c.override_steps,
        hold_ticks=core.hold_ticks,
        switches=c.switches,
        decisions_cut=core.chain.cut,
    )
    if held is not None:
        problems.append(f"learning paused: mixture {held}")
    values.update(
        ticks=c.ticks,
        forwarded=c.forwarded,
        silent_ticks=c.silent_ticks,
        zero_probability_ticks=c.zero_probability_ticks,
        invalid_probability_ticks=c.invalid_probability_ticks,
        messages_forwarded=c.messages_forwarded,
        transitions=c.transitions,
        unlearned_transitions=c.unlearned,
        pairing_dropped=core.assembler.dropped,
        learning_enabled=core.learning_enabled,
    )
    if not core.lockstep:
        values.update(timer_pairing(core))
    if core.learner is None:
        problems.append("waiting for the first valid state")
    else:
        learned, labels = learning_vector(core)
        values.update(zip(labels, learned, strict=True))
        values.update(steps=int(values["steps"]), ticks=c.ticks)  # counts, not the vector's floats
        values["probabilities"] = ",".join(f"{p:.4f}" for p in core.mixture(None))  # the trusted one while guarded
        values["policy_dim"] = core.learner.theta.size // len(core.controllers)  # d of softmax(Theta f(s))
        values.update({key: int(value) for key, value in core.learner.stats().items()
                       if key in ("critic_resets", "actor_updates", "pending", "updates")})  # counts
        if not np.all(np.isfinite(learned)):
            level = DiagnosticStatus.ERROR
            problems.insert(0, "learner diverged (non-finite theta or critic)")
    if c.stale_forwarded:
        level = DiagnosticStatus.ERROR
        problems.insert(0, f"{c.stale_forwarded} stale commands stopped at the last guard")
    if extra.get("callback_errors"):
        problems.append(f"{extra['callback_errors']} callback errors caught (last: {extra.get('last_callback_error')})")
    if problems and level == DiagnosticStatus.OK:
        level = DiagnosticStatus.WARN
    status.level = level
    status.message = "; ".join(problems) if problems else "all controllers fresh"
    status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    return status


def timer_pairing(core: MixerCore) -> dict[str, Any]:
    """Timer mode: how rewards meet ticks (core/tick_window.py), and the latest tick the learner got."""
    values: dict[str, Any] = {
        "reward_aggregation": core.assembler.aggregation,
        "ticks_without_reward": core.assembler.ticks_without_reward,
        "rewards_after_done": core.assembler.rewards_after_done,
        "forwarding": core.forwarding,
    }
    if core.last_learned is not None:
        start, end, reward = core.last_learned
        values.update(last_learned_window=f"{start:.6f},{end:.6f}", last_learned_reward=f"{reward:.6f}")
    return values


class SwitchRate:
    """Switches of the forwarded controller per second, between two diagnostics."""

    def __init__(self) -> None:
        self._last: tuple[int, float] | None = None

    def update(self, switches: int, now: float) -> float:
        last, self._last = self._last, (switches, now)
        if last is None or now <= last[1]:
            return 0.0
        return (switches - last[0]) / (now - last[1])
