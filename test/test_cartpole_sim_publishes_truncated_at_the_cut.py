"""cartpole_sim over DDS: the step limit's cut is published as truncated (and done), a fall as done alone.

The test drives the sim itself: zero force for the first episode, which the 5-step limit cuts
(the pole cannot fall from |theta| <= 0.05 rad in 5 steps of 20 ms), then a 300 N push, which
throws the cart past x_limit = 0.1 m or the pole past its limit within a few steps (a fall).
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
from std_msgs.msg import Bool, Float64  # noqa: E402

pytestmark = pytest.mark.ros

def test_cut_is_truncated_and_fall_is_terminated(ros_domain_id: int) -> None:
    command = [sys.executable, "-m", "improper_ros.nodes.cartpole_sim_node", "--ros-args", "-p", "max_steps:=5",
               "-p", "x_limit:=0.1", "-p", "kick_period:=0.3"]
    with started([command]) as (sim,), ObserverNode("driver", ros_domain_id) as driver:
        node, executor = driver.node, driver.executor
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        command_pub = node.create_publisher(Float64, "command", qos)
        dones: list[bool] = []
        truncations: list[bool] = []
        answered: set[tuple[int, int]] = set()

        def answer(state: JointState) -> None:
            stamp = (state.header.stamp.sec, state.header.stamp.nanosec)
            if stamp not in answered:  # a re-sent state is answered once
                answered.add(stamp)
                command_pub.publish(Float64(data=300.0 if any(dones) else 0.0))

        node.create_subscription(JointState, "state", answer, qos)
        node.create_subscription(Bool, "done", lambda m: dones.append(m.data), qos)
        node.create_subscription(Bool, "truncated", lambda m: truncations.append(m.data), qos)
        deadline = time.monotonic() + 30.0
        while sum(dones) < 2 and time.monotonic() < deadline:
            assert sim.poll() is None, "cartpole_sim died"
            executor.spin_once(timeout_sec=0.05)
        end = time.monotonic() + 0.5  # the last step's truncated flag may trail its done flag
        while len(truncations) < len(dones) and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        assert sum(dones) >= 2, f"only {dones} in 30 s"
        first, second = [i for i, done in enumerate(dones) if done][:2]
        assert first == 4  # the 5-step limit
        assert truncations[: first + 1] == [False] * 4 + [True]  # the cut: truncated and done
        assert second - first < 5  # the push made it fall before the next cut
        assert truncations[first + 1: second + 1] == [False] * (second - first)  # a fall: done alone
