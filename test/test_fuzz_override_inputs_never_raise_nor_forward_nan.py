"""Fuzz the real MixerNode's override-input and lock callbacks beside the mixture's: nothing escapes
them, a command with NaN or inf from an input is never forwarded, and override traffic never
reaches the learner.

As test_fuzz_mixer_node_callbacks_never_raise.py, the callbacks rclpy would call are called
directly. The joystick input `topics.joy` (priority 100) outranks the mixture; a lock at 50
masks the mixture but not the joystick.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import pytest
import rclpy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64

from improper_ros.nodes.mixer_node import MixerNode

DOMAIN_ID = 153
NODE_ARGS = [
    "-p", "controllers:=[a,b]", "-p", "command_type:=std_msgs/msg/Float64", "-p", "state_size:=2",
    "-p", "command_timeout:=3600.0", "-p", "actor_batch:=2", "-p", "critic_batch:=1", "-p", "critic_iterations:=1",
    "-p", "topics.joy.topic:=joy", "-p", "topics.joy.timeout:=3600.0", "-p", "topics.joy.priority:=100",
    "-p", "locks.stop.topic:=stop", "-p", "locks.stop.timeout:=0.0", "-p", "locks.stop.priority:=50",
]  # fmt: skip
NUMBER = st.one_of(st.floats(-10.0, 10.0), st.sampled_from([math.nan, math.inf, -math.inf]))


@st.composite
def messages(draw: st.DrawFn) -> tuple[str, Any]:
    topic = draw(st.sampled_from(["state", "reward", "controllers/a/command", "controllers/b/command", "joy", "stop"]))
    if topic == "state":
        return topic, JointState(position=draw(st.lists(st.floats(0.0, 5.0), min_size=2, max_size=2)))
    if topic == "stop":
        return topic, Bool(data=draw(st.booleans()))
    return topic, Float64(data=draw(NUMBER))


@pytest.fixture
def node_args():
    rclpy.init(args=["--ros-args", *NODE_ARGS], domain_id=DOMAIN_ID)
    yield
    rclpy.try_shutdown()


def test_overrides_and_locks_never_raise_and_nan_is_never_forwarded(node_args: None) -> None:
    @settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(st.lists(messages(), min_size=1, max_size=40))
    def run(stream: list[tuple[str, Any]]) -> None:
        node = MixerNode()
        try:
            forwarded: list[Any] = []
            node.arbitration._publish = forwarded.append  # what would go out on `command` from an input
            calls = {s.topic_name.lstrip("/"): s.callback for s in node.subscriptions}
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                for topic, msg in stream:
                    learned_before = node.core.counters.transitions
                    calls[topic](msg)
                    if topic == "joy" and node.core.held is not None:
                        assert node.core.counters.transitions == learned_before, "an override taught the learner"
            assert all(math.isfinite(m.data) for m in forwarded), "NaN or inf forwarded from an input"
            bad = sum(topic == "joy" and not math.isfinite(msg.data) for topic, msg in stream)
            assert node.arbitration.rejected == bad
            assert node.core.counters.stale_forwarded == 0
        finally:
            node.destroy_node()

    run()
