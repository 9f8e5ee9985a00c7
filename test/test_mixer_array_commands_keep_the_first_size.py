"""Array commands keep one size, over DDS: with `command_size: 0` (the default) the first valid array
command fixes it, and later commands of another size are rejected and counted in /diagnostics.

A timer-mode mixer over two controllers `a` and `b` played by the test process, with
std_msgs/Float64MultiArray commands. Both first send 2 values, and the mixer forwards them (the
positive signal); then `b` sends 3 values, a fixed number of times. None of them may go out on
`command`, `rejected_command` must count every one, and `command_size` says 2. Before issue 21 the
3-value commands were forwarded.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from dds_observer import ObserverNode, mixer_statuses
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from waiting import wait_for

from improper_ros.experiments.demos.ros_processes import NodeProcess, parameter_args

pytestmark = pytest.mark.ros

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
WRONG = 40  # 3-value commands b sends


def test_the_first_array_size_holds_and_others_are_counted(ros_domain_id: int, tmp_path: Path) -> None:
    parameters = {"controllers": "[a,b]", "command_type": "std_msgs/msg/Float64MultiArray", "tick": "timer",
                  "rate_hz": "50.0", "algorithm": "fixed", "command_timeout": "0.5"}
    mixer = NodeProcess("mixer_node", parameter_args(parameters), ros_domain_id, tmp_path / "mixer.log", "mixer")
    probe = ObserverNode("array_size_probe", ros_domain_id)
    node, lock = probe.node, probe.lock
    forwarded: list[list[float]] = []
    diagnostics: dict[str, str] = {}

    def on_command(msg: Float64MultiArray) -> None:
        with lock:
            forwarded.append(list(msg.data))

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in mixer_statuses(msg):
            with lock:
                diagnostics.update(status)

    node.create_subscription(Float64MultiArray, "command", on_command, RELIABLE)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
    state_pub = node.create_publisher(JointState, "state", 10)
    pubs = {name: node.create_publisher(Float64MultiArray, f"controllers/{name}/command", RELIABLE) for name in "ab"}
    outgoing = {"a": [1.0, 2.0], "b": [3.0, 4.0]}
    sent_wrong = [0]

    def tick() -> None:
        state_pub.publish(JointState(position=[1.0, 2.0]))
        for name, values in outgoing.items():
            if len(values) == 3:
                if sent_wrong[0] >= WRONG:
                    continue
                sent_wrong[0] += 1
            pubs[name].publish(Float64MultiArray(data=values))

    node.create_timer(0.02, tick)
    probe.spin()
    try:
        wait_for(lambda: {(1.0, 2.0), (3.0, 4.0)} <= {tuple(v) for v in list(forwarded)}, 30.0,
                 "both controllers' 2-value commands forwarded")
        outgoing["b"] = [5.0, 6.0, 7.0]
        wait_for(lambda: sent_wrong[0] >= WRONG, 10.0, "b's 3-value commands sent")
        wait_for(lambda: diagnostics.get("rejected_command") == str(WRONG), 5.0,
                 f"rejected_command = {WRONG} in /diagnostics")
        with lock:
            assert all(len(values) == 2 for values in forwarded), "a command of another size went out"
            assert diagnostics["command_size"] == "2"
            assert "expected 2" in diagnostics.get("last_rejection", "")
        assert mixer.alive()
    finally:
        probe.close()
        mixer.stop()
