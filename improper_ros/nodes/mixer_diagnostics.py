"""What the mixer reports: the /diagnostics status and the mixer/learning vector.

Counter keys are cumulative numbers, so the evaluation report can take the
largest value of every key mentioning "stale" or "rejected" as the run total:
`stale_forwarded` (must stay 0), `stale_<name>` (ticks that controller was
excluded as stale), `rejected_state|reward|command`. `mixture` says whether
the mixture is forwarding, or who holds it off ("overridden by teleop",
"masked by e_stop") and so why nothing is being learned.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from improper_ros.core.mixer_core import MixerCore, theta_of


def learning_vector(core: MixerCore) -> tuple[list[float], list[str]]:
    """theta per controller, TD-error scale, critic norm, learner steps and ticks, with labels."""
    learner = core.learner
    values = [
        *theta_of(learner),
        float(getattr(learner, "last_td_scale", 0.0)),
        float(np.linalg.norm(getattr(learner, "w", np.zeros(0)))),
        float(getattr(learner, "steps", 0)),
        float(core.counters.ticks),
    ]
    labels = [*(f"theta_{n}" for n in core.controllers), "td_error_scale", "critic_norm", "steps", "ticks"]
    return values, labels


def mixer_status(
    core: MixerCore, now: float, rejected: Mapping[str, int], extra: Mapping[str, Any], name: str
) -> DiagnosticStatus:
    """One DiagnosticStatus: ERROR on a guard violation or a non-finite learner, WARN when degraded."""
    status = DiagnosticStatus(name="improper_ros: mixer", hardware_id=name)
    values: dict[str, Any] = {f"rejected_{k}": v for k, v in rejected.items()}
    c = core.counters
    values.update(stale_forwarded=c.stale_forwarded, **extra)
    problems: list[str] = []
    level = DiagnosticStatus.OK
    for i, controller in enumerate(core.controllers):
        fresh = core.is_fresh(i, now)
        received = core.buffers[i].last_received
        values[f"fresh_{controller}"] = fresh
        values[f"stale_{controller}"] = c.stale_ticks.get(controller, 0)
        values[f"age_{controller}"] = "never" if received is None else f"{max(now - received, 0.0):.3f}"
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
        transitions=c.transitions,
        unlearned_transitions=c.unlearned,
        pairing_dropped=core.assembler.dropped,
        learning_enabled=core.learning_enabled,
    )
    if core.learner is None:
        problems.append("waiting for the first valid state")
    else:
        learned, labels = learning_vector(core)
        values.update(zip(labels, learned, strict=True))
        values["probabilities"] = ",".join(f"{p:.4f}" for p in core.learner.probabilities())
        values["critic_resets"] = getattr(core.learner, "critic_resets", 0)
        if not np.all(np.isfinite(learned)):
            level = DiagnosticStatus.ERROR
            problems.insert(0, "learner diverged (non-finite theta or critic)")
    if c.stale_forwarded:
        level = DiagnosticStatus.ERROR
        problems.insert(0, f"{c.stale_forwarded} stale commands stopped at the last guard")
    if problems and level == DiagnosticStatus.OK:
        level = DiagnosticStatus.WARN
    status.level = level
    status.message = "; ".join(problems) if problems else "all controllers fresh"
    status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    return status


class SwitchRate:
    """Switches of the forwarded controller per second, between two diagnostics."""

    def __init__(self) -> None:
        self._last: tuple[int, float] | None = None

    def update(self, switches: int, now: float) -> float:
        last, self._last = self._last, (switches, now)
        if last is None or now <= last[1]:
            return 0.0
        return (switches - last[0]) / (now - last[1])
