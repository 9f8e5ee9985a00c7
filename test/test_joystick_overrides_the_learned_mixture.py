"""Joystick over learning, over DDS: a teleop input at priority 100 pre-empts the learned mixture of
two queue schedulers from its first message; when teleop goes silent, mixing resumes after its
timeout; the learner receives no transition from the teleop period.

The graph is the queue demo's (queue_sim lock-step, serve0 and serve1, the NAC mixer), plus a
twist_mux input `topics.teleop` given on the command line. The test process is the joystick: it
publishes std_msgs/Int32 2 ("serve nothing", an index no scheduler answers with) at 20 Hz, so
every forwarded 2 is a teleop message, and each steps the simulator.

Measured here (three runs, 2 loaded cores): the first teleop message came back on `command`
1.5-7.7 ms after it was sent (asserted: before the joystick's next message, 50 ms); mixing
resumed 0.51-0.65 s after the last teleop message (timeout 0.5 s; asserted < 0.8 s).
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from requirements import require

require("rclpy")
from dds_observer import ObserverNode, mixer_statuses  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Int32  # noqa: E402
from waiting import wait_for  # noqa: E402

from improper_ros.experiments.demos.ros_processes import NodeProcess, package_config, stop_all  # noqa: E402

pytestmark = pytest.mark.ros

TELEOP = 2
TELEOP_TIMEOUT = 0.5
TELEOP_PERIOD = 1.0 / 20.0
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
SLACK = 0.3  # DDS both ways and a 50 Hz poll, on two loaded cores


class Joystick(ObserverNode):
    def __init__(self, domain: int) -> None:
        super().__init__("joystick", domain)
        self.commands: list[tuple[float, int]] = []
        self.diagnostics: tuple[float, dict[str, str]] = (0.0, {})
        self.sent: list[float] = []
        self.publishing = False
        self.publisher = self.node.create_publisher(Int32, "teleop", RELIABLE)
        self.node.create_subscription(Int32, "command", self._on_command, RELIABLE)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self.node.create_timer(TELEOP_PERIOD, self._tick)
        self.spin()

    def _tick(self) -> None:
        if self.publishing:
            with self.lock:
                self.sent.append(time.monotonic())
            self.publisher.publish(Int32(data=TELEOP))

    def _on_command(self, msg: Int32) -> None:
        with self.lock:
            self.commands.append((time.monotonic(), msg.data))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in mixer_statuses(msg):
            with self.lock:
                self.diagnostics = (time.monotonic(), status)

    def between(self, start: float, end: float = float("inf")) -> list[tuple[float, int]]:
        with self.lock:
            return [(t, v) for t, v in self.commands if start <= t <= end]

    def diagnostics_after(self, since: float, timeout: float = 5.0) -> dict[str, str]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                at, values = self.diagnostics
            if at > since:
                return values
            time.sleep(0.05)
        raise AssertionError("no mixer diagnostics")


def test_teleop_pre_empts_learning_and_mixing_resumes_after_its_timeout(tmp_path: Path, ros_domain_id: int) -> None:
    params = ["--params-file", str(package_config("queue_demo.yaml"))]
    teleop = ["-p", "topics.teleop.topic:=teleop", "-p", f"topics.teleop.timeout:={TELEOP_TIMEOUT}",
              "-p", "topics.teleop.priority:=100"]
    joystick = Joystick(ros_domain_id)
    processes = [
        NodeProcess("queue_controller_node", [*params, "-r", f"__node:={name}"], ros_domain_id,
                    tmp_path / f"{name}.log", name)
        for name in ("serve0", "serve1")
    ]
    processes.append(NodeProcess("mixer_node", [*params, *teleop], ros_domain_id, tmp_path / "mixer.log", "mixer"))
    processes.append(NodeProcess("queue_sim_node", [*params, "-p", "max_steps:=0"], ros_domain_id,
                                 tmp_path / "queue_sim.log", "queue_sim"))
    try:
        wait_for(lambda: joystick.node.count_subscribers("teleop") >= 1, 20.0, "the mixer's teleop input")
        wait_for(lambda: len(joystick.between(0.0)) > 2000, 30.0, "the learned mixture running")
        before = joystick.diagnostics_after(time.monotonic())
        assert int(before["transitions"]) > 0 and before["mixture"] == "forwarding"

        joystick.publishing = True
        wait_for(lambda: joystick.sent, 2.0, "the first teleop message")
        first_sent = joystick.sent[0]
        time.sleep(2.0)
        during = joystick.diagnostics_after(time.monotonic())
        time.sleep(1.0)
        late = joystick.diagnostics_after(time.monotonic())
        joystick.publishing = False
        time.sleep(TELEOP_PERIOD)  # a tick already running may still send one
        with joystick.lock:
            sent = list(joystick.sent)
        last_sent = sent[-1]

        teleop_period = joystick.between(first_sent, last_sent + SLACK)
        first_two = next(t for t, v in teleop_period if v == TELEOP)
        assert first_two - first_sent < TELEOP_PERIOD, "the first teleop message itself is forwarded"
        assert all(v == TELEOP for t, v in teleop_period if t >= first_two), "no mixture command during teleop"
        assert sum(v == TELEOP for _, v in joystick.between(0.0)) == len(sent), "every teleop message is forwarded"

        assert late["mixture"] == "overridden by teleop"
        assert int(during["transitions"]) == int(late["transitions"]), "no transition reaches the learner"
        assert int(late["override_steps"]) > int(during["override_steps"])
        assert int(late["unlearned_transitions"]) >= int(before["unlearned_transitions"])

        wait_for(lambda: any(v != TELEOP for _, v in joystick.between(last_sent)), 5.0, "mixing to resume")
        resumed = next(t for t, v in joystick.between(last_sent) if v != TELEOP)
        # twist_mux's expiry: more than the timeout after the last message reached the mixer
        assert TELEOP_TIMEOUT - 0.05 < resumed - last_sent < TELEOP_TIMEOUT + SLACK, resumed - last_sent
        time.sleep(1.5)
        after = joystick.diagnostics_after(time.monotonic())
        assert int(after["transitions"]) > int(late["transitions"]), "learning resumes with mixing"
        assert after["mixture"] == "forwarding" and after["stale_forwarded"] == "0"
    finally:
        joystick.close()
        stop_all(processes)
