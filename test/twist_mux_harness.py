"""twist_mux's system-test set-up against the mixer (imported by test_twist_mux_*.py).

As in twist_mux's test/rate_publishers.py: publishers that repeat a message at
a rate until stopped, one per input and lock topic, and a subscriber to the
output. The mixer runs as a real process, started on twist_mux's own YAML with
only the node name remapped (-r __node:=twist_mux).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dds_observer import ObserverNode
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, TwistStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool, String
from waiting import wait_for

from improper_ros.experiments.demos.ros_processes import NodeProcess, parameter_args

CONFIG = Path(__file__).parent / "twist_mux_system_config.yaml"
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def twist(x: float = 0.0, r: float = 0.0) -> Twist:
    t = Twist()
    t.linear.x, t.angular.z = x, r
    return t


def twist_mux_process(domain: int, logs: Path, parameters: dict[str, str] | None = None) -> NodeProcess:
    args = ["-r", "__node:=twist_mux", "--params-file", str(CONFIG)]
    args += parameter_args(parameters)
    return NodeProcess("mixer_node", args, domain, logs / "twist_mux.log", "twist_mux")


class RatePublishers(ObserverNode):
    """The test side: rate publishers on the inputs and locks, a record of everything on `command`."""

    def __init__(self, domain: int, output_type: type = Twist) -> None:
        super().__init__("twist_mux_test", domain)
        self.received: list[tuple[float, Any]] = []  # (monotonic receipt time, message)
        self.active: list[tuple[float, str]] = []
        self.status: tuple[float, dict[str, str]] = (0.0, {})  # the latest "twist_mux: Twist mux status"
        # inputs carry the output's type, as in twist_mux (use_stamped switches both)
        self.stamped = output_type is TwistStamped
        types = {"vel_1": output_type, "vel_2": output_type, "vel_3": output_type, "lock_1": Bool, "lock_2": Bool}
        self._publishers = {topic: self.node.create_publisher(kind, topic, RELIABLE) for topic, kind in types.items()}
        self._repeat: dict[str, tuple[Any, float, float]] = {}  # topic -> (message, period, next time)
        self.node.create_subscription(output_type, "command", self._on_command, RELIABLE)
        self.node.create_subscription(String, "mixer/active", self._on_active, LATCHED)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self.node.create_timer(0.005, self._tick)
        self.spin()

    def pub(self, topic: str, message: Any, rate: float | None = None) -> None:
        """Publish now and, with a rate (Hz), again and again until stop(topic). Twists go out stamped
        (with the time of the first) when the inputs are TwistStamped."""
        if self.stamped and isinstance(message, Twist):
            message = TwistStamped(twist=message)
            message.header.stamp = self.node.get_clock().now().to_msg()
        with self.lock:
            self._publishers[topic].publish(message)
            if rate:
                self._repeat[topic] = (message, 1.0 / rate, time.monotonic() + 1.0 / rate)
            else:
                self._repeat.pop(topic, None)

    def stop(self, topic: str) -> None:
        with self.lock:
            self._repeat.pop(topic, None)

    def _tick(self) -> None:
        now = time.monotonic()
        with self.lock:
            for topic, (message, period, due) in list(self._repeat.items()):
                if now >= due:
                    self._publishers[topic].publish(message)
                    self._repeat[topic] = (message, period, due + period)

    def _on_command(self, msg: Any) -> None:
        with self.lock:
            self.received.append((time.monotonic(), msg))

    def _on_active(self, msg: String) -> None:
        with self.lock:
            self.active.append((time.monotonic(), msg.data))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == "twist_mux: Twist mux status":
                with self.lock:
                    self.status = (time.monotonic(), {kv.key: kv.value for kv in status.values})

    def status_after(self, since: float, timeout: float = 3.0) -> dict[str, str]:
        """The first twist_mux status received after `since` (1 Hz, as twist_mux's)."""
        self.wait_for(lambda: self.status[0] > since, timeout, "the Twist mux status")
        with self.lock:
            return dict(self.status[1])

    def since(self, start: float, end: float = float("inf")) -> list[Any]:
        with self.lock:
            return [m for t, m in self.received if start <= t <= end]

    def wait_for(self, condition: Callable[[], Any], timeout: float, what: str) -> Any:
        return wait_for(condition, timeout, what, poll=0.02)

    def wait_for_message(self, wanted: Any, since: float, timeout: float = 3.0) -> float:
        """Receipt time of the first `wanted` on `command` after `since`."""
        def first() -> float | None:
            with self.lock:
                return next((t for t, m in self.received if t >= since and m == wanted), None)
        return self.wait_for(first, timeout, f"{wanted} on command")


__all__ = ["CONFIG", "RatePublishers", "TwistStamped", "twist", "twist_mux_process"]
