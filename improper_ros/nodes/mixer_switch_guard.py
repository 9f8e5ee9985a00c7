"""The mixer's side of the guarded switch (core/switch_guard.py): the candidate file, mixer/guard, /diagnostics.

`guard_candidate` is read and checked whole at start-up, as the mixer's own checkpoint is (format,
every field, controllers, algorithm; core/checkpoint_schema.py): a file that does not fit stops the
start with one line naming the parameter. It is an input: never moved aside or written. Its learner
is built, and the checkpoint's learner state loaded into it, when the first state gives the state
size (as the mixer's own learner is); at the switch it becomes the mixer's learner. If loading fails
then (another learner's fingerprint), the trusted mixture stays for good and mixer/guard says why.

mixer/guard (std_msgs/String, one JSON object per look, reliable and transient-local so a late
subscriber sees the latest): look, tick, candidate, segments, bound (lower bound on the candidate's
value, reward per tick), trusted_value, estimate, difference_bound, delta, ess, switched, reason.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from improper_ros.core.checkpoint import CheckpointError, NotOurCheckpoint, load_checkpoint
from improper_ros.core.checkpoint_schema import check_mixer_checkpoint
from improper_ros.core.learner import Learner
from improper_ros.core.mixer_core import MixerCore
from improper_ros.core.switch_guard import GuardLook, SwitchGuard
from improper_ros.nodes.checked_parameters import StartupParameterError
from improper_ros.nodes.guard_parameters import guard_settings, trusted_mixture

GUARD_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
ALLOWED = "a checkpoint file for this mixer's controllers and algorithm (e.g. from improper-ros learn); empty = the " \
          "mixer's own learner"


def read_candidate(path: str, controllers: list[str], algorithm: str) -> dict[str, Any]:
    """The candidate checkpoint's payload, checked whole; StartupParameterError saying what does not fit."""
    def refuse(problem: str) -> StartupParameterError:
        return StartupParameterError("mixer", "guard_candidate", path, ALLOWED, problem)

    try:
        payload = load_checkpoint(path)
    except (NotOurCheckpoint, CheckpointError) as error:
        raise refuse(f"it {error}") from None
    if payload is None:
        raise refuse("no such file")
    try:
        check_mixer_checkpoint(payload, controllers, algorithm)
    except ValueError as error:
        raise refuse(str(error)) from None
    return payload


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None  # strict JSON: no Infinity on the topic


class MixerSwitchGuard:
    """Built by the mixer node when switch_guard is ope_lower_bound."""

    def __init__(self, node: Any, values: dict[str, Any], controllers: list[str]) -> None:
        self.node = node
        self.settings = guard_settings(values)
        self.trusted = np.asarray(trusted_mixture(values, len(controllers)), dtype=float)
        self.path = values["guard_candidate"]
        self.payload = read_candidate(self.path, controllers, values["algorithm"]) if self.path else None
        self.label = f"checkpoint {self.path}" if self.path else "the mixer's learner"
        self.publisher = node.create_publisher(String, "mixer/guard", GUARD_QOS)
        self.guard: SwitchGuard | None = None

    def install(self, core: MixerCore, make_learner: Callable[[], Learner]) -> None:
        """Once the mixer's learner exists: the candidate's learner (from the file) and the guard."""
        candidate_learner = None
        refusal = None
        if self.payload is not None:
            candidate_learner = make_learner()
            try:
                candidate_learner.load_state_dict(self.payload["learner"])
            except ValueError as error:
                refusal = f"candidate {self.path} does not fit this mixer ({error}): keeping the trusted mixture"
                candidate_learner = None

        def candidate(state: np.ndarray | None) -> np.ndarray:
            return (candidate_learner if candidate_learner is not None else core.learner).probabilities(state)

        self.guard = SwitchGuard(self.trusted, candidate, self.label, self.settings)
        core.set_guard(self.guard, candidate_learner)
        core.on_guard_look = self.publish
        if refusal is not None:
            self.guard.refuse(refusal)
            self.node.get_logger().error(refusal)
            self._send({"look": 0, "candidate": self.label, "switched": False, "reason": refusal})

    def publish(self, look: GuardLook) -> None:
        record = look.as_dict()
        for key in ("bound", "trusted_value", "estimate", "difference_bound"):
            record[key] = _finite(record[key])
        self._send(record)
        logger = self.node.get_logger()
        if look.switched:
            logger.info(f"guard look {look.look}: {self.label} switched in (bound {look.bound:.6g} > trusted value "
                        f"{look.trusted_value:.6g} over {look.segments} segments)")

    def _send(self, record: dict[str, Any]) -> None:
        self.publisher.publish(String(data=json.dumps(record)))

    def diagnostics(self) -> dict[str, Any]:
        guard = self.guard
        values: dict[str, Any] = {"guard_candidate": self.label}
        if guard is None:
            return {**values, "guard": "waiting for the first state"}
        look = guard.last_look
        values.update(guard_switched=guard.switched, guard_looks=guard.looks)
        if guard.refusal is not None:
            values["guard"] = guard.refusal
        elif look is None:
            values["guard"] = f"trusted mixture until the first look (every {self.settings.period} ticks)"
        else:
            values.update(guard_bound=f"{look.bound:.6g}", guard_trusted_value=f"{look.trusted_value:.6g}",
                          guard_segments=look.segments, guard="switched" if guard.switched else "trusted mixture")
        return values
