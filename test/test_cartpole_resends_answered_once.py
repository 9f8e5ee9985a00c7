"""cartpole_sim re-sends an unanswered state with a new stamp (+1 ns each), and
lqr_controller answers every stamp once: a repeated stamp gets no second answer.

The mixer numbers each controller's answers by state, so one extra answer
would shift every later one by a step.
"""

from __future__ import annotations

import sys
import time

import pytest
from requirements import require

require("rclpy")
from dds_observer import ObserverNode, started  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

pytestmark = pytest.mark.ros

KICK = 0.3


def test_resends_get_new_stamps_and_one_answer_each(ros_domain_id: int) -> None:
    commands = [
        [sys.executable, "-m", "improper_ros.nodes.cartpole_sim_node", "--ros-args",
         "-p", f"kick_period:={KICK}", "-p", "min_subscribers:=2"],
        [sys.executable, "-m", "improper_ros.nodes.lqr_controller_node", "--ros-args",
         "-p", "controller_name:=k"],
    ]
    with started(commands) as processes, ObserverNode("listener", ros_domain_id) as listener:
        node, executor = listener.node, listener.executor
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        repeat_pub = node.create_publisher(JointState, "state", qos)
        states: list[JointState] = []
        answers: list[float] = []
        # The sim starts once its state has 2 listeners and someone could command. Its first states can
        # then be answered before the controller's publisher has matched this node's subscription (seen:
        # the first answers lost), so a state of our own must get its answer here before the sim may start.
        probe = JointState(name=["x", "theta"], position=[0.0, 0.0], velocity=[0.0, 0.0])
        probe.header.stamp.nanosec = 1
        node.create_subscription(JointState, "state", lambda m: m.header != probe.header and states.append(m), qos)
        node.create_subscription(Float64, "controllers/k/command", lambda m: answers.append(m.data), qos)
        deadline = time.monotonic() + 30.0
        while not answers and time.monotonic() < deadline:
            repeat_pub.publish(probe)  # the same stamp: answered once
            end = time.monotonic() + 0.2
            while not answers and time.monotonic() < end:
                executor.spin_once(timeout_sec=0.02)
        assert answers, "the controller never answered within 30 s"
        answers.clear()
        node.create_publisher(Float64, "command", qos)  # now the sim starts
        deadline = time.monotonic() + 30.0
        while len(states) < 4 and time.monotonic() < deadline:
            assert all(p.poll() is None for p in processes), "a node process died"
            executor.spin_once(timeout_sec=0.05)
        assert len(states) >= 4, f"only {len(states)} states in 30 s"
        # nobody commanded: the same s_0 each time, stamp dt + k ns for the k-th re-send
        stamps = [s.header.stamp.sec * 10**9 + s.header.stamp.nanosec for s in states[:4]]
        assert stamps[0] == 20_000_000
        assert [b - a for a, b in zip(stamps, stamps[1:], strict=False)] == [1, 1, 1]
        assert all(list(s.position) == list(states[0].position) for s in states[:4])
        # a state with the newest stamp again is not answered a second time
        seen = len(states)
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        repeat_pub.publish(states[-1])
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.02)
        stamped = {s.header.stamp.sec * 10**9 + s.header.stamp.nanosec for s in states}
        assert len(states) >= seen + 1  # our own repeat came back to us too
        assert len(stamped) < len(states)
        # one answer per stamp (the newest re-send's answer may still be on its way), never two
        assert len(stamped) - 1 <= len(answers) <= len(stamped), (len(answers), len(stamped), len(states))
