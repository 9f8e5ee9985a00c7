"""HotPathLoop serves its group's subscriptions on the calling thread; the executor serves the rest
on ColdPathThread; their callbacks never overlap; subscriptions come and go while it waits; the
group's timers run on the hot path; unclaimed, a plain executor serves the group."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Int32

from improper_ros.nodes.hot_path import ColdPathThread, HotPathLoop, enable_hot_path

pytestmark = pytest.mark.ros
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


class Probe(Node):
    """Hot subscription `hot`, a cold 500 Hz timer; both note which thread ran them and any overlap."""

    def __init__(self, context: Context) -> None:
        super().__init__("hot_path_probe", context=context)
        self.group = enable_hot_path(self)
        self.received: dict[str, list[int]] = {"hot": [], "late": []}
        self.hot_threads: set[int] = set()
        self.busy = False
        self.overlaps = 0
        self.cold_calls = 0
        self.create_subscription(Int32, "hot", lambda m: self._hot("hot", m), RELIABLE, callback_group=self.group)
        self.create_timer(0.002, self._cold)
        self.poll_threads: list[int] = []
        self.create_timer(0.01, lambda: self.poll_threads.append(threading.get_ident()), callback_group=self.group)

    def _enter(self) -> None:
        if self.busy:
            self.overlaps += 1
        self.busy = True

    def _hot(self, topic: str, msg: Int32) -> None:
        self._enter()
        self.hot_threads.add(threading.get_ident())
        self.received[topic].append(msg.data)
        time.sleep(0.0002)  # long enough for an overlap to be seen if the lock did not hold
        self.busy = False

    def _cold(self) -> None:
        self._enter()
        self.cold_calls += 1
        time.sleep(0.0002)
        self.busy = False


def wait_until(done: Callable[[], bool], step: Callable[[], None], seconds: float = 10.0) -> None:
    deadline = time.monotonic() + seconds
    while not done() and time.monotonic() < deadline:
        step()


@pytest.fixture
def graph(ros_domain_id: int) -> Iterator[tuple[Probe, Node, SingleThreadedExecutor]]:
    """The probe, a talker node in the same context, and an executor holding the probe."""
    context = Context()
    rclpy.init(context=context, domain_id=ros_domain_id)
    probe = Probe(context)
    talker = Node("hot_path_talker", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe)
    try:
        yield probe, talker, executor
    finally:
        executor.shutdown()
        probe.destroy_node()
        talker.destroy_node()
        context.try_shutdown()


def test_hot_and_cold_paths(graph: tuple[Probe, Node, SingleThreadedExecutor]) -> None:
    probe, talker, executor = graph
    hot_pub = talker.create_publisher(Int32, "hot", RELIABLE)
    late_pub = talker.create_publisher(Int32, "late", RELIABLE)
    loop = HotPathLoop(probe, probe.group, probe.callback_lock)
    cold = ColdPathThread(executor, probe.callback_lock)
    cold.start()
    try:
        wait_until(lambda: hot_pub.get_subscription_count() > 0, lambda: time.sleep(0.05))
        for i in range(300):
            hot_pub.publish(Int32(data=i))
        wait_until(lambda: len(probe.received["hot"]) >= 300, lambda: loop.spin_once(0.1))
        assert probe.received["hot"] == list(range(300)), "hot messages lost or reordered"
        assert probe.hot_threads == {threading.get_ident()}, "hot callbacks ran off the calling thread"
        assert probe.cold_calls > 0, "the executor's timer never ran on the cold path"
        assert probe.overlaps == 0, "a hot and a cold callback ran at the same time"
        assert cold.error is None
        assert probe.poll_threads and set(probe.poll_threads) == {threading.get_ident()}, "timer not on the hot path"

        # added while the loop waits: creating it wakes the wait (long before its 5 s timeout)
        def add_late() -> None:
            time.sleep(0.3)
            with probe.callback_lock:
                probe.late = probe.create_subscription(
                    Int32, "late", lambda m: probe._hot("late", m), RELIABLE, callback_group=probe.group
                )

        adder = threading.Thread(target=add_late)
        adder.start()
        started = time.monotonic()
        loop.spin_once(5.0)
        assert time.monotonic() - started < 2.5, "a new hot subscription did not wake the loop"
        adder.join()
        wait_until(lambda: late_pub.get_subscription_count() > 0, lambda: loop.spin_once(0.05))
        late_pub.publish(Int32(data=7))
        wait_until(lambda: bool(probe.received["late"]), lambda: loop.spin_once(0.1))
        assert probe.received["late"] == [7]

        # destroyed while the loop waits on it: the wait ends normally, later spins skip it
        remover = threading.Timer(0.2, lambda: probe.destroy_subscription(probe.late))
        remover.start()
        loop.spin_once(0.5)
        remover.join()
        late_pub.publish(Int32(data=8))
        for _ in range(5):
            loop.spin_once(0.05)
        assert probe.received["late"] == [7]
    finally:
        cold.stop()
        loop.destroy()
    assert cold.error is None and not cold.is_alive()


def test_unclaimed_group_is_served_by_a_plain_executor(graph: tuple[Probe, Node, SingleThreadedExecutor]) -> None:
    probe, talker, executor = graph
    hot_pub = talker.create_publisher(Int32, "hot", RELIABLE)
    wait_until(lambda: hot_pub.get_subscription_count() > 0, lambda: time.sleep(0.05))
    for i in range(20):
        hot_pub.publish(Int32(data=i))
    wait_until(lambda: len(probe.received["hot"]) >= 20, lambda: executor.spin_once(timeout_sec=0.1))
    assert probe.received["hot"] == list(range(20))
    wait_until(lambda: bool(probe.poll_threads), lambda: executor.spin_once(timeout_sec=0.1))
    assert probe.poll_threads and set(probe.poll_threads) == {threading.get_ident()}, "unclaimed group timer not run"
