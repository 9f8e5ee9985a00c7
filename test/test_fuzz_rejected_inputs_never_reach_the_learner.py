"""Fuzz the mixer's input path: malformed messages interleaved with valid traffic never change theta or w.

Two mixers with the same seed: one is fed the whole stream through the
adapters and the core, the way MixerNode's callbacks feed them; its twin is
fed only the messages an independent oracle calls valid, and for a malformed
reward the core's on_rejected_reward (a reward message that arrived takes its
step's place, unlearned, so lock-step pairing cannot slip by one for good).
Rejected states and commands must leave no trace; both twins end with
identical theta, w, counters and the same forwarded commands, and nothing but InputRejected is ever raised by the
adapters. `test_fuzz_mixer_node_callbacks_never_raise.py` runs the same
check through the real node's subscription callbacks.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import pytest
from geometry_msgs.msg import Twist
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray, Int32

from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.mixer_core import MixerCore
from improper_ros.nodes.message_adapters import InputRejected, check_command, check_reward, state_to_array

FUZZ = settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.too_slow])

CONTROLLERS = ["a", "b", "c"]
STATE_SIZE = 2
# short batches so that a stream of a few dozen messages runs whole critic and actor steps
LEARNER = dict(actor_batch=2, critic_batch=1, critic_iterations=1)

NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
HUGE = st.sampled_from([1e300, -1e300, 1.7976931348623157e308])
ORDINARY = st.floats(-100.0, 100.0)
NUMBER = st.one_of(ORDINARY, ORDINARY, ORDINARY, NON_FINITE, HUGE)
COMMAND_TYPES = ("int32", "float64", "array", "twist")


@dataclass
class Event:
    """One message as the node would receive it; `valid` is the oracle's verdict."""

    topic: str  # "state", "reward" or "command"
    values: list[float]
    valid: bool
    controller: str = ""
    joint_state: bool = True


@st.composite
def state_events(draw: st.DrawFn) -> Event:
    size = draw(st.sampled_from([STATE_SIZE, STATE_SIZE, STATE_SIZE, 0, 1, 3, 7]))
    values = draw(st.lists(NUMBER, min_size=size, max_size=size))
    valid = size == STATE_SIZE and all(math.isfinite(v) for v in values)
    return Event("state", values, valid, joint_state=draw(st.booleans()))


@st.composite
def reward_events(draw: st.DrawFn) -> Event:
    value = draw(NUMBER)
    return Event("reward", [value], math.isfinite(value))


def command_events(command_type: str) -> st.SearchStrategy[Event]:
    @st.composite
    def build(draw: st.DrawFn) -> Event:
        name = draw(st.sampled_from([*CONTROLLERS, *CONTROLLERS, "ghost", ""]))
        if command_type == "int32":
            values = [float(draw(st.integers(-3, 3)))]
        elif command_type == "float64":
            values = [draw(NUMBER)]
        elif command_type == "array":
            values = draw(st.lists(NUMBER, min_size=1, max_size=3))
        else:
            values = draw(st.lists(NUMBER, min_size=6, max_size=6))
        valid = name in CONTROLLERS and all(math.isfinite(v) for v in values)
        return Event("command", values, valid, controller=name)

    return build()


@st.composite
def valid_ticks(draw: st.DrawFn, command_type: str) -> list[Event]:
    """A whole valid step (state, every controller's answer, reward), so streams get far enough to learn.

    Its numbers come from one drawn integer: drawing each one costs more than the
    mixer takes to process it, and the malformed messages are where variety matters.
    """
    k = draw(st.integers(0, 2**16))
    state = Event("state", [float(k % 17 - 8), (k % 5) * 0.5], True)
    width = {"int32": 1, "float64": 1, "array": 2, "twist": 6}[command_type]
    answers = [
        Event("command", [float((k + i) % 3 - 1)] * width, True, controller=name) for i, name in enumerate(CONTROLLERS)
    ]
    return [state, *answers, Event("reward", [-float(k % 7)], True)]


def streams(command_type: str) -> st.SearchStrategy[list[Event]]:
    """Opens with a valid step (the node sizes its learner on the first valid state); then anything."""
    single = st.one_of(state_events(), reward_events(), command_events(command_type)).map(lambda e: [e])
    pieces = st.lists(st.one_of(valid_ticks(command_type), single), min_size=8, max_size=30)
    return st.tuples(valid_ticks(command_type), pieces).map(lambda t: t[0] + [e for piece in t[1] for e in piece])


def to_message(event: Event, command_type: str) -> Any:
    """A fresh message per delivery: check_command clamps in place, the twins must not share one."""
    v = event.values
    if event.topic == "state":
        return JointState(position=v) if event.joint_state else Float64MultiArray(data=v)
    if event.topic == "reward":
        return Float64(data=v[0])
    if command_type == "int32":
        return Int32(data=int(v[0]))
    if command_type == "float64":
        return Float64(data=v[0])
    if command_type == "array":
        return Float64MultiArray(data=v)
    twist = Twist()
    twist.linear.x, twist.linear.y, twist.linear.z, twist.angular.x, twist.angular.y, twist.angular.z = v
    return twist


@dataclass
class NodeLikeMixer:
    """MixerNode's input handling without rclpy: adapters, then the core; rejections are counted.

    Unknown controller names cannot reach the node (it subscribes only to its
    controllers' topics), so here they go straight to MixerCore.on_command,
    whose contract is to raise ValueError before touching anything.
    """

    algorithm: str
    limits: tuple[float, ...]
    core: MixerCore = field(init=False)
    state_size: int = 0
    rejected: dict[str, int] = field(default_factory=lambda: {"state": 0, "reward": 0, "command": 0})
    forwarded: list[tuple[int, int, list[float]]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.core = MixerCore(CONTROLLERS, None, seed=7, command_timeout=3600.0, now=0.0)

    def deliver(self, event: Event, msg: Any, now: float) -> None:
        try:
            if event.topic == "state":
                state = state_to_array(msg, self.state_size)
                if self.core.learner is None:
                    self.state_size = self.core.state_dim = state.size
                    config = ACILConfig(algorithm=self.algorithm, **LEARNER)
                    self.core.set_learner(ACIL(config, len(CONTROLLERS), state.size))
                self._record(self.core.on_state(state, now))
            elif event.topic == "reward":
                self.core.on_reward(check_reward(msg.data))
            else:
                checked = check_command(msg, self.limits)
                if event.controller not in CONTROLLERS:
                    before = snapshot(self)
                    with pytest.raises(ValueError):
                        self.core.on_command(event.controller, checked, now)
                    assert snapshot(self) == before, "a rejected controller name changed the mixer"
                    self.rejected["command"] += 1
                    return
                self._record(self.core.on_command(event.controller, checked, now))
        except InputRejected:
            self.rejected[event.topic] += 1
            if event.topic == "reward":
                self.core.on_rejected_reward()

    def _record(self, decision: Any) -> None:
        if decision is not None:
            command = decision.command
            if isinstance(command, Twist):
                values = [command.linear.x, command.linear.y, command.linear.z, command.angular.x]
            else:
                data = command.data
                values = [float(x) for x in data] if not isinstance(data, int | float) else [float(data)]
            self.forwarded.append((decision.tick, decision.controller, values))


def snapshot(mixer: NodeLikeMixer) -> dict[str, Any]:
    """Everything a rejected input must not change: learned weights, counters, RNG, pairing."""
    core = mixer.core
    learner = core.learner
    return {
        "theta": None if learner is None else learner.theta.tolist(),
        "w": None if learner is None else learner.w.tolist(),
        "steps": None if learner is None else learner.steps,
        "counters": asdict(core.counters),
        "tick": core.tick,
        "rng": repr(core.rng.bit_generator.state),
        "buffers": [(b.last_received, b.last_tick) for b in core.buffers],
        "pairing": {k: v for k, v in vars(core.assembler).items() if isinstance(v, int)},
        "forwarded": list(mixer.forwarded),
    }


@FUZZ
@given(
    st.sampled_from(COMMAND_TYPES).flatmap(lambda kind: st.tuples(st.just(kind), streams(kind))),
    st.sampled_from(["nac", "ac"]),
    st.sampled_from([(), (-1.0, 1.0), (-1e9, 1e9)]),
)
def test_malformed_messages_leave_theta_w_and_decisions_as_if_never_sent(
    drawn: tuple[str, list[Event]], algorithm: str, limits: tuple[float, ...]
) -> None:
    command_type, stream = drawn
    fed_everything = NodeLikeMixer(algorithm, limits)
    fed_valid_only = NodeLikeMixer(algorithm, limits)
    for now, message in enumerate(stream):
        before = None if message.valid else snapshot(fed_everything)
        fed_everything.deliver(message, to_message(message, command_type), float(now))
        if message.valid:
            fed_valid_only.deliver(message, to_message(message, command_type), float(now))
        elif message.topic == "reward":
            fed_valid_only.core.on_rejected_reward()
            assert snapshot(fed_everything)["theta"] == before["theta"], "a refused reward was learned from"
        else:
            assert snapshot(fed_everything) == before, f"rejected {message} changed the mixer"

    invalid = [e for e in stream if not e.valid]
    assert sum(fed_everything.rejected.values()) == len(invalid)
    assert sum(fed_valid_only.rejected.values()) == 0
    everything, valid_only = snapshot(fed_everything), snapshot(fed_valid_only)
    assert everything == valid_only
    learner = fed_everything.core.learner
    # --hypothesis-show-statistics: how often the stream got far enough to move theta
    event(f"actor steps: {min(learner.actor_updates, 2)}{'+' if learner.actor_updates >= 2 else ''}")
    assert np.all(np.isfinite(learner.theta)) and np.all(np.isfinite(learner.w))
