"""`mixer/active` says `idle` whenever the learned mixture forwards nothing, over DDS.

A lock-step mixer (tick: state) over two real controller processes, the test process playing the
environment. First `mixer/active` says `mixture` while commands are forwarded; then the states
stop: the controllers, answering states, stay "fresh" by the lock-step rule, but nothing is
forwarded, and `mixer/active` says `idle` once state_timeout (1 s) has passed (measured: 1.00 s
after the last state; the test allows 2 s; before issue 21 it said `mixture` for good). With
states again it says `mixture`; with the controllers stopped while states go on, `idle` again.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest
from mixer_dds_harness import Harness, controller, mixer
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

pytestmark = pytest.mark.ros

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_active_is_idle_without_states_and_without_controllers(ros_domain_id: int, tmp_path: Path) -> None:
    harness = Harness(ros_domain_id)
    lock = threading.Lock()
    active: list[tuple[float, str]] = []

    def on_active(msg: String) -> None:
        with lock:
            active.append((time.monotonic(), msg.data))

    def now_says(word: str) -> bool:
        with lock:
            return bool(active) and active[-1][1] == word

    harness.node.create_subscription(String, "mixer/active", on_active, LATCHED)
    controllers = [controller(f"c{i}", i, ros_domain_id, tmp_path) for i in range(2)]
    node = mixer(ros_domain_id, tmp_path, {"controllers": "[c0,c1]", "tick": "state", "state_timeout": "1.0"})
    try:
        start = time.monotonic()
        harness.wait_for_values({0, 1}, start, timeout=30.0)
        harness.wait_for(lambda: now_says("mixture"), 5.0, "mixer/active = mixture while forwarding")

        harness.publish_states = False
        silent = time.monotonic()
        harness.wait_for(lambda: now_says("idle"), 2.0, "mixer/active = idle once no state comes")
        with lock:
            idle_at = active[-1][0]
        print(f"idle {idle_at - silent:.2f} s after the last state")
        time.sleep(0.5)
        assert harness.values_between(idle_at) == set(), "nothing may be forwarded while it says idle"

        harness.publish_states = True
        harness.wait_for(lambda: now_says("mixture"), 5.0, "mixer/active = mixture with states again")

        for process in controllers:
            process.stop()
        harness.wait_for(lambda: now_says("idle"), 5.0, "mixer/active = idle with the controllers gone")
        assert node.alive()
    finally:
        node.stop()
        for process in controllers:
            process.stop()
        harness.close()
