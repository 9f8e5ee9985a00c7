"""cartpole_sim and lqr_controller as real processes over DDS keep the pole up.

A relay in the test forwards controllers/k/command to command, as the mixer
would with a single controller, and watches the state and done topics.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from requirements import require

rclpy = require("rclpy")
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Bool, Float64  # noqa: E402

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[1]
STEPS = 150


@pytest.fixture
def domain_env() -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(os.getpid() % 20 + 160)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return env


@pytest.fixture
def nodes(domain_env: dict[str, str]):
    commands = [
        [sys.executable, "-m", "improper_ros.nodes.cartpole_sim_node",
         "--ros-args", "-p", "max_steps:=100000", "-p", "kick_period:=0.2"],
        [sys.executable, "-m", "improper_ros.nodes.lqr_controller_node",
         "--ros-args", "-p", "controller_name:=k", "-p", "pole_inertia:=0.0083541667"],
    ]
    processes = [subprocess.Popen(c, env=domain_env, cwd=REPO) for c in commands]
    yield processes
    for process in processes:
        process.terminate()
    for process in processes:
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def test_lqr_node_balances_simulated_cartpole(nodes, domain_env, monkeypatch) -> None:
    monkeypatch.setenv("ROS_DOMAIN_ID", domain_env["ROS_DOMAIN_ID"])
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("relay", context=context)
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        command_pub = node.create_publisher(Float64, "command", qos)
        states: list[JointState] = []
        dones: list[bool] = []
        node.create_subscription(
            Float64, "controllers/k/command", lambda m: command_pub.publish(m), qos
        )
        node.create_subscription(JointState, "state", states.append, qos)
        node.create_subscription(Bool, "done", lambda m: dones.append(m.data), qos)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + 60.0
        while len(dones) < STEPS and time.monotonic() < deadline:
            assert all(p.poll() is None for p in nodes), "a node process died"
            executor.spin_once(timeout_sec=0.1)
        assert len(dones) >= STEPS, f"only {len(dones)} steps in 60 s"
        assert not any(dones), "the pole fell or the episode was reset"
        thetas = [s.position[s.name.index("theta")] for s in states]
        assert max(abs(t) for t in thetas) < math.radians(12.0)
        # one state per step: the lock-step loop neither skips nor doubles steps
        stamps = [s.header.stamp.sec + s.header.stamp.nanosec * 1e-9 for s in states[-50:]]
        gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
        assert all(abs(g - 0.02) < 1e-6 for g in gaps), gaps
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
