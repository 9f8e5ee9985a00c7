"""cartpole_sim and lqr_controller as real processes over DDS keep the pole up.

A relay in the test forwards controllers/k/command to command, as the mixer
would with a single controller, and watches the state and done topics.
"""

from __future__ import annotations

import math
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

STEPS = 150


def test_lqr_node_balances_simulated_cartpole(ros_domain_id: int) -> None:
    commands = [
        [sys.executable, "-m", "improper_ros.nodes.cartpole_sim_node",
         "--ros-args", "-p", "max_steps:=100000", "-p", "kick_period:=0.2"],
        [sys.executable, "-m", "improper_ros.nodes.lqr_controller_node",
         "--ros-args", "-p", "controller_name:=k", "-p", "pole_inertia:=0.0083541667"],
    ]
    with started(commands) as nodes, ObserverNode("relay", ros_domain_id) as relay:
        node = relay.node
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        command_pub = node.create_publisher(Float64, "command", qos)
        states: list[JointState] = []
        dones: list[bool] = []
        node.create_subscription(
            Float64, "controllers/k/command", lambda m: command_pub.publish(m), qos
        )
        node.create_subscription(JointState, "state", states.append, qos)
        node.create_subscription(Bool, "done", lambda m: dones.append(m.data), qos)
        deadline = time.monotonic() + 60.0
        while len(dones) < STEPS and time.monotonic() < deadline:
            assert all(p.poll() is None for p in nodes), "a node process died"
            relay.executor.spin_once(timeout_sec=0.1)
        assert len(dones) >= STEPS, f"only {len(dones)} steps in 60 s"
        assert not any(dones), "the pole fell or the episode was reset"
        thetas = [s.position[s.name.index("theta")] for s in states]
        assert max(abs(t) for t in thetas) < math.radians(12.0)
        # one state per step: the lock-step loop neither skips nor doubles steps
        stamps = [s.header.stamp.sec + s.header.stamp.nanosec * 1e-9 for s in states[-50:]]
        gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
        assert all(abs(g - 0.02) < 1e-6 for g in gaps), gaps
