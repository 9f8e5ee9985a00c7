"""Replay republishes a bag over DDS with its original gaps, scaled by the rate."""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from improper_ros.bag.writer import BagWriter

GAP_NS = 200_000_000
COUNT = 6

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def _write_bag(path: Path) -> None:
    with BagWriter(path) as bag:
        bag.add_topic("/counter", "std_msgs/msg/Int32")
        bag.add_topic("/other", "std_msgs/msg/Int32")
        for index in range(COUNT):
            value = bag.typestore.types["std_msgs/msg/Int32"](data=index)
            bag.write_message("/counter", 5_000_000_000 + index * GAP_NS, value)
            bag.write_message("/other", 5_000_000_000 + index * GAP_NS, value)


def _receive_while_playing(bag: Path, rate: float, **play_options: object) -> list[tuple[float, int]]:
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import Int32

    from improper_ros.nodes.replay_node import play

    context = Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    received: list[tuple[float, int]] = []
    node = rclpy.create_node("replay_listener", context=context)
    topic = "/renamed" if play_options.get("remaps") else "/counter"
    node.create_subscription(Int32, topic, lambda m: received.append((time.monotonic(), m.data)), 100)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    player = threading.Thread(target=play, args=(bag,), kwargs={"rate": rate, "start_delay": 1.5, **play_options})
    player.start()
    try:
        while player.is_alive():
            executor.spin_once(timeout_sec=0.01)
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline and len(received) < COUNT:
            executor.spin_once(timeout_sec=0.05)
    finally:
        player.join(timeout=10)
        node.destroy_node()
        executor.shutdown()
        context.try_shutdown()
    return received


@pytest.fixture(autouse=True)
def _own_domain(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROS_DOMAIN_ID", str(os.getpid() % 20 + 60))


@pytest.mark.parametrize("rate", [1.0, 4.0])
def test_gaps_follow_bag_timing_scaled_by_rate(tmp_path: Path, rate: float) -> None:
    _write_bag(tmp_path / "bag")

    received = _receive_while_playing(tmp_path / "bag", rate)

    assert [value for _, value in received] == list(range(COUNT))
    arrivals = np.array([stamp for stamp, _ in received])
    gaps = np.diff(arrivals)
    expected = GAP_NS / 1e9 / rate
    # The player schedules against one start time, so a late delivery (this machine is shared and
    # noisy) does not shift the rest: judge the typical gap and the whole span, not the worst gap.
    assert abs(np.median(gaps) - expected) < 0.1 * expected, gaps
    span = arrivals[-1] - arrivals[0]
    assert abs(span - expected * (COUNT - 1)) < 0.1 * expected * (COUNT - 1), gaps


def test_topic_selection_and_remap(tmp_path: Path) -> None:
    _write_bag(tmp_path / "bag")

    received = _receive_while_playing(tmp_path / "bag", 8.0, topics=["counter"], remaps={"/counter": "/renamed"})

    assert [value for _, value in received] == list(range(COUNT))
