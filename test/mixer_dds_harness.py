"""A timer-mode mixer graph over DDS for the mixer's integration tests (imported by test_mixer_*.py).

Controllers are real queue_controller processes on the 4-queue path graph
running `serve:i`, so controller ci always answers with the constant i: every
forwarded value on `command` names its source. The test process plays the
environment (a stamped state at STATE_HZ, a reward per state), may publish
lock topics, and records what the mixer forwards.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from dds_observer import ObserverNode, mixer_statuses
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64, Float64MultiArray, Int32
from std_srvs.srv import Trigger
from waiting import wait_for

from improper_ros.experiments.demos.ros_processes import NodeProcess, parameter_args

STATE_HZ = 50.0
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def domain_for(offset: int) -> int:
    """This test's own ROS_DOMAIN_ID in 120..139."""
    return 120 + (os.getpid() + offset) % 20


def controller(name: str, value: int, domain: int, logs: Path) -> NodeProcess:
    """A controller that always publishes `value` (serve:value on path4) on controllers/<name>/command."""
    args = ["-r", f"__node:={name}", "-p", f"name:={name}", "-p", f"policy:=serve:{value}", "-p", "network:=path4"]
    return NodeProcess("queue_controller_node", args, domain, logs / f"{name}.log", name)


def mixer(domain: int, logs: Path, parameters: dict[str, str], log_name: str = "mixer.log") -> NodeProcess:
    defaults = {
        "tick": "timer",
        "rate_hz": "50.0",
        "command_type": "std_msgs/msg/Int32",
        "state_type": "sensor_msgs/msg/JointState",
        "algorithm": "fixed",
        "command_timeout": "0.3",
    }
    args = parameter_args({**defaults, **parameters})
    return NodeProcess("mixer_node", args, domain, logs / log_name, "mixer")


class Harness(ObserverNode):
    """Environment + observer node in the test process, spun on a background thread."""

    def __init__(self, domain: int, locks: Sequence[str] = ()) -> None:
        super().__init__("mixer_test_harness", domain)
        self.commands: list[tuple[float, int]] = []  # (monotonic receipt time, value)
        self.probabilities: list[tuple[float, list[float], str]] = []
        self.learning: list[tuple[float, dict[str, float]]] = []
        self.diagnostics: dict[str, str] = {}
        self.diagnostics_at = 0.0  # monotonic receipt time of the latest /diagnostics
        self.diagnostics_history: list[tuple[float, dict[str, str]]] = []  # every mixer status, in order
        self.publish_rewards = True
        self.reward_of: Callable[[int | None], float] | None = None  # reward from the last command; None: -6
        self.publish_states = True  # False: the environment falls silent (no state, no reward)
        self.lock_values: dict[str, bool | None] = {topic: None for topic in locks}  # None: silent
        self._state_pub = self.node.create_publisher(JointState, "state", 10)
        self._reward_pub = self.node.create_publisher(Float64, "reward", RELIABLE)
        self._lock_pubs = {topic: self.node.create_publisher(Bool, topic, 10) for topic in locks}
        self.node.create_subscription(Int32, "command", self._on_command, RELIABLE)
        self.node.create_subscription(Float64MultiArray, "mixer/probabilities", self._on_probabilities, RELIABLE)
        self.node.create_subscription(Float64MultiArray, "mixer/learning", self._on_learning, RELIABLE)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self.set_client = self.node.create_client(SetParameters, "/mixer/set_parameters")
        self.get_client = self.node.create_client(GetParameters, "/mixer/get_parameters")
        self.save_client = self.node.create_client(Trigger, "/mixer/save")
        self.node.create_timer(1.0 / STATE_HZ, self._tick)
        self.spin()

    # --- environment ---------------------------------------------------------
    def _tick(self) -> None:
        if not self.publish_states:
            return
        state = JointState(position=[3.0, 1.0, 2.0, 0.0])
        state.header.stamp = self.node.get_clock().now().to_msg()
        if self.publish_rewards:
            with self.lock:
                last = self.commands[-1][1] if self.commands else None
            reward = -6.0 if self.reward_of is None else float(self.reward_of(last))
            self._reward_pub.publish(Float64(data=reward))
        self._state_pub.publish(state)
        for topic, value in self.lock_values.items():
            if value is not None:
                self._lock_pubs[topic].publish(Bool(data=value))

    # --- observations --------------------------------------------------------
    def _on_command(self, msg: Int32) -> None:
        with self.lock:
            self.commands.append((time.monotonic(), msg.data))

    def _on_probabilities(self, msg: Float64MultiArray) -> None:
        with self.lock:
            self.probabilities.append((time.monotonic(), list(msg.data), msg.layout.dim[0].label))

    def _on_learning(self, msg: Float64MultiArray) -> None:
        labels = msg.layout.dim[0].label.split(",")
        with self.lock:
            self.learning.append((time.monotonic(), dict(zip(labels, msg.data, strict=True))))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in mixer_statuses(msg):
            with self.lock:
                self.diagnostics = status
                self.diagnostics_at = time.monotonic()
                self.diagnostics_history.append((self.diagnostics_at, self.diagnostics))

    def values_between(self, start: float, end: float = float("inf")) -> set[int]:
        with self.lock:
            return {v for t, v in self.commands if start <= t <= end}

    def wait_for(self, condition: Callable[[], Any], timeout: float, what: str) -> Any:
        return wait_for(condition, timeout, what)

    def wait_for_values(self, values: set[int], since: float, timeout: float = 15.0) -> None:
        self.wait_for(lambda: values <= self.values_between(since), timeout, f"forwarded values {values}")

    def diagnostics_since(self, since: float, timeout: float = 3.0) -> dict[str, str]:
        """The first /diagnostics received after `since` (they come at 1 Hz)."""
        self.wait_for(lambda: self.diagnostics_at > since, timeout, "diagnostics")
        with self.lock:
            return dict(self.diagnostics)

    def ready_to_forward(self, controllers: Sequence[str], timeout: float = 20.0) -> None:
        """The positive signal before an absence: the mixer reports every controller fresh (it hears
        their commands) and its `command` publisher is in our graph (what it forwards would reach us)."""
        def ready() -> bool:
            with self.lock:
                fresh = all(self.diagnostics.get(f"fresh_{name}") == "True" for name in controllers)
            return fresh and self.node.count_publishers("command") >= 1
        self.wait_for(ready, timeout, f"the mixer hearing {', '.join(controllers)} with its output matched")

    def ticking(self, ticks: int, timeout: float = 15.0) -> tuple[float, float]:
        """(start, end): receipt times of two /diagnostics between which the mixer ticked `ticks` times
        or more, so an absence watched in between was watched on a running mixer, not for a fixed sleep."""
        self.wait_for(lambda: self.diagnostics_at > time.monotonic() - 1.5, 3.0, "a current /diagnostics")
        with self.lock:
            start, target = self.diagnostics_at, int(self.diagnostics["ticks"]) + ticks

        def counted() -> bool:
            with self.lock:
                return int(self.diagnostics["ticks"]) >= target
        self.wait_for(counted, timeout, f"{ticks} more mixer ticks")
        with self.lock:
            return start, self.diagnostics_at

    def diagnostic(self, key: str) -> str | None:
        with self.lock:
            return self.diagnostics.get(key)

    # --- services ------------------------------------------------------------
    def _call(self, client: Any, request: Any, timeout: float = 10.0) -> Any:
        if not client.wait_for_service(timeout_sec=timeout):
            raise AssertionError(f"service {client.srv_name} not available")
        future = client.call_async(request)
        self.wait_for(future.done, timeout, f"reply from {client.srv_name}")
        return future.result()

    def set_parameter(self, name: str, value: Any) -> tuple[bool, str]:
        request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        result = self._call(self.set_client, request).results[0]
        return result.successful, result.reason

    def get_parameter(self, name: str) -> Any:
        value = self._call(self.get_client, GetParameters.Request(names=[name])).values[0]
        return Parameter.from_parameter_msg(_named(name, value)).value

    def save(self) -> bool:
        return self._call(self.save_client, Trigger.Request()).success



def _named(name: str, value: Any) -> Any:
    from rcl_interfaces.msg import Parameter as ParameterMsg

    return ParameterMsg(name=name, value=value)
