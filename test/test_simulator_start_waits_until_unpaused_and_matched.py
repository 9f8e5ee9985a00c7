"""nodes/start_gate.py: a simulator publishes nothing while `paused`, and its first message waits until
its publishers have matched every subscription the graph shows (at most MATCH_WAIT s)."""

from __future__ import annotations

import time

import pytest
from requirements import require

rclpy = require("rclpy")
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Int32  # noqa: E402

from improper_ros.nodes import start_gate  # noqa: E402
from improper_ros.nodes.checked_parameters import CheckedParameters  # noqa: E402
from improper_ros.nodes.publication_counts import CountedPublisher  # noqa: E402

pytestmark = pytest.mark.ros


class _Sim(CheckedParameters, rclpy.node.Node):
    def __init__(self, context, paused: bool) -> None:
        super().__init__("gate_sim", context=context, parameter_overrides=[Parameter("paused", value=paused)])
        self.pub = CountedPublisher.create(self, Int32, "gated", 10)
        self.starts = 0
        self.gate = start_gate.StartGate(self, [self.pub], self._start)

    def _start(self) -> None:
        self.starts += 1
        self.pub.publish(Int32(data=0))


def _until(condition, executor, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return condition()


def test_paused_then_matched_then_started_once(ros_domain_id: int) -> None:
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain_id)
    try:
        sim = _Sim(context, paused=True)
        listener = rclpy.create_node("gate_listener", context=context)
        got: list[int] = []
        listener.create_subscription(Int32, "gated", lambda m: got.append(m.data), 10)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(sim)
        executor.add_node(listener)
        assert _until(lambda: sim.pub.publisher.get_subscription_count() == 1, executor)
        assert not sim.gate.open() and sim.gate.phase() == "paused" and sim.starts == 0
        sim.set_parameters([Parameter("paused", value=False)])
        assert sim.gate.open() and sim.starts == 1 and sim.gate.phase() == "running"
        assert sim.gate.open() and sim.starts == 1  # on_start runs once
        assert _until(lambda: got == [0], executor)
        sim.set_parameters([Parameter("paused", value=True)])
        assert not sim.gate.open()
    finally:
        rclpy.try_shutdown(context=context)


def test_an_unmatched_subscription_holds_the_start_then_is_named(ros_domain_id: int,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(start_gate, "MATCH_WAIT", 0.3)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain_id)
    try:
        sim = _Sim(context, paused=False)
        # the graph shows one subscription more than the publisher has matched: held, then started anyway
        monkeypatch.setattr(sim, "count_subscribers", lambda topic: sim.pub.publisher.get_subscription_count() + 1)
        assert sim.gate.unmatched() == ["/gated (0 of 1)"]
        assert not sim.gate.open() and sim.starts == 0 and sim.gate.phase() == "waiting"
        time.sleep(0.35)
        assert sim.gate.open() and sim.starts == 1
    finally:
        rclpy.try_shutdown(context=context)
