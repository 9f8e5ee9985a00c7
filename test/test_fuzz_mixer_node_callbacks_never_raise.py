"""Fuzz the real MixerNode's subscription callbacks: nothing escapes them, rejected input leaves no trace.

An exception out of a callback stops `rclpy.spin`, i.e. kills the mixer, so
malformed states, rewards and commands must be counted and dropped. The
callbacks are called directly (the ones rclpy would call, found by topic on
the node's subscriptions), not over DDS: a message costs microseconds that
way, so a few hundred streams fit in seconds. Two nodes with the same seed:
one gets every message, its twin only the valid ones (and, for a refused
reward, the core's on_rejected_reward: in lock-step a reward message that
arrived takes its step's place, so the pairing cannot slip); learning and
counters must end identical. Every callback is wrapped by the mixer's callback
guard (nodes/mixer_guard.py), which would count an exception instead of
raising it, so each test also asserts the guard caught nothing.

The timer-mode fuzz drives a one-hot or sparse fixed mixture with controllers
that speak or fall silent at random, and runs every timer callback (the tick,
diagnostics, the arbitration check) between messages: a tick whose fresh
controllers all have probability 0 must forward nothing and raise nothing
(it once raised "no controller is available" and ended the process).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict
from typing import Any

import numpy as np
import pytest
import rclpy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from improper_ros.nodes.mixer_node import MixerNode

DOMAIN_ID = 152  # nothing is spun, but the nodes still join a domain: keep off the shared ones
CONTROLLERS = ["a", "b"]
NODE_ARGS = [
    "-p", f"controllers:=[{','.join(CONTROLLERS)}]",
    "-p", "command_type:=std_msgs/msg/Float64",
    "-p", "state_size:=2",
    # wall-clock freshness must not differ between the twins: nothing goes stale in a test
    "-p", "command_timeout:=3600.0",
    # short batches: a stream of a few dozen messages runs critic and actor steps
    "-p", "actor_batch:=2", "-p", "critic_batch:=1", "-p", "critic_iterations:=1",
]  # fmt: skip

NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
NUMBER = st.one_of(st.floats(-100.0, 100.0), st.floats(-100.0, 100.0), NON_FINITE, st.sampled_from([1e300, -1e300]))


@contextmanager
def ros(args: list[str]) -> Iterator[None]:
    rclpy.init(args=["--ros-args", *args], domain_id=DOMAIN_ID)
    try:
        yield
    finally:
        rclpy.try_shutdown()


def callbacks(node: MixerNode) -> dict[str, Callable[[Any], None]]:
    return {subscription.topic_name.lstrip("/"): subscription.callback for subscription in node.subscriptions}


# (topic, payload, valid): the oracle's verdict comes from DESIGN.md, not from the adapters
@st.composite
def messages(draw: st.DrawFn) -> tuple[str, list[float], bool]:
    topic = draw(st.sampled_from(["state", "state", "reward", "controllers/a/command", "controllers/b/command"]))
    size = draw(st.sampled_from([2, 2, 2, 0, 1, 3])) if topic == "state" else 1
    values = draw(st.lists(NUMBER, min_size=size, max_size=size))
    return topic, values, len(values) == (2 if topic == "state" else 1) and all(map(math.isfinite, values))


def to_message(topic: str, values: list[float]) -> Any:
    if topic == "state":
        return JointState(position=values)
    return Float64(data=values[0])


def learned(node: MixerNode) -> dict[str, Any]:
    learner = node.core.learner
    return {
        "theta": None if learner is None else learner.theta.tolist(),
        "w": None if learner is None else learner.w.tolist(),
        "counters": asdict(node.core.counters),
        "tick": node.core.tick,
    }


def test_malformed_messages_never_raise_out_of_callbacks_nor_change_learning() -> None:
    with ros(NODE_ARGS):

        @settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
        @given(st.lists(messages(), min_size=1, max_size=40))
        def run(stream: list[tuple[str, list[float], bool]]) -> None:
            fed_everything, fed_valid_only = MixerNode(), MixerNode()
            try:
                everything, valid_only = callbacks(fed_everything), callbacks(fed_valid_only)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)  # 1e300 squared by the features
                    for topic, values, valid in stream:
                        before = learned(fed_everything)
                        everything[topic](to_message(topic, values))
                        if valid:
                            valid_only[topic](to_message(topic, values))
                        elif topic == "reward":
                            fed_valid_only.core.on_rejected_reward()
                        else:
                            assert learned(fed_everything) == before, f"rejected {topic} {values} changed learning"
                assert sum(fed_everything.rejected.values()) == sum(not valid for *_, valid in stream)
                assert learned(fed_everything) == learned(fed_valid_only)
                assert fed_everything.guard.total == 0 and fed_valid_only.guard.total == 0
                if fed_everything.core.learner is not None:
                    assert np.all(np.isfinite(fed_everything.core.learner.theta))
            finally:
                fed_everything.destroy_node()
                fed_valid_only.destroy_node()

        run()


TIMER_CONTROLLERS = ["a", "b", "c"]
TIMER_ARGS = [
    "-p", f"controllers:=[{','.join(TIMER_CONTROLLERS)}]",
    "-p", "command_type:=std_msgs/msg/Float64",
    "-p", "state_size:=2",
    "-p", "tick:=timer",
    "-p", "algorithm:=fixed",
    "-p", "command_timeout:=0.001",  # wall clock: a controller is fresh only right after it spoke
]  # fmt: skip


def timer_events() -> st.SearchStrategy:
    commands = [f"controllers/{name}/command" for name in TIMER_CONTROLLERS]
    kinds = st.sampled_from(["state", "reward", "tick", "tick", *commands])
    return st.lists(st.tuples(kinds, st.floats(-10.0, 10.0)), min_size=1, max_size=60)


@pytest.mark.parametrize("probabilities", ["[0.0, 1.0, 0.0]", "[0.25, 0.0, 0.75]", "[1.0, 0.0, 0.0]"])
def test_a_timer_mixer_whose_fixed_mixture_has_no_fresh_controller_never_raises(probabilities: str) -> None:
    zero = [i for i, p in enumerate(yaml_floats(probabilities)) if p == 0.0]
    with ros([*TIMER_ARGS, "-p", f"fixed_probabilities:={probabilities}"]):

        @settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
        @given(timer_events())
        def run(stream: list[tuple[str, float]]) -> None:
            node = MixerNode()
            sent: list[int] = []
            node.publish_command = lambda msg: sent.append(node.core.last_decision.controller)
            try:
                subscribed = callbacks(node)
                for kind, value in stream:
                    if kind == "tick":
                        for timer in node.timers:
                            timer.callback()
                    elif kind == "state":
                        subscribed["state"](JointState(position=[value, 0.0]))
                    else:
                        subscribed[kind](Float64(data=value))
                assert node.guard.total == 0, node.guard.diagnostics()
                assert not set(sent) & set(zero), "a controller of probability 0 was forwarded"
                counters = node.core.counters
                assert counters.stale_forwarded == 0
                assert counters.ticks == counters.forwarded + counters.silent_ticks + counters.overridden_ticks
            finally:
                node.destroy_node()

        run()


def yaml_floats(text: str) -> list[float]:
    return [float(v) for v in text.strip("[]").split(",")]


@pytest.mark.parametrize("limits", ["[-.inf, 1.0]", "[.nan, .nan]", "[2.0, 1.0]"])
def test_bad_command_limits_at_start_up_are_refused_with_a_reason(limits: str) -> None:
    """Once a start-up value skipped validation and math.ceil(-inf) raised out of the command callback."""
    with ros(["-p", f"command_limits:={limits}"]), pytest.raises(ValueError, match="command_limits"):
        MixerNode()
