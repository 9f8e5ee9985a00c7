"""A lean loop for a node's per-tick subscriptions, beside rclpy's executor for the rest.

rclpy's SingleThreadedExecutor rebuilds its wait set from every entity of the
node (about 20 for the mixer: parameter services, ~/save, ~/reset, timers,
lock topics) and wraps each callback in a Task, once per callback. The
mixer serves 1 + M + 1 messages per lock-step tick (state, M answers,
reward), so that overhead, not the mixer's own work, set its latency and
loop rate (measured: 65 us of Python work per tick against a loop period of
about 700 us).

Here the subscriptions and timers a node puts in its `HotPathGroup` are
never seen by the executor once a HotPathLoop has claimed the group
(`can_execute` is then False). `HotPathLoop.spin_once` waits on just those
subscriptions and timers (rcl timers in the same wait set, so a timer on the
ROS clock follows /clock under use_sim_time) and calls their callbacks
directly, one message per ready subscription per wait, as the executor does:
on the executor's thread, each timer firing would have the Python-heavy
executor hold the GIL for ~0.1-0.2 ms, late for whatever message the hot path
was woken for. A subscription the node `poll`s is left out of the wait and
taken when the node asks (a path follower takes the newest odometry when
its command timer fires, instead of waking for every message at twice its
rate). Under use_sim_time the loop also serves rclpy's own /clock
subscription: a sim-time node gets a clock message for every simulator
state, and through the executor each one cost the path followers about as
much as all their own work (bench/robot_graph_profile.py). The executor
serves everything else on a background thread (`ColdPathThread`); a lock
shared by both means callbacks still never run concurrently, so node code
stays single-threaded in effect.
Unclaimed (the node spun by any rclpy executor) the group is an ordinary
mutually exclusive one. The rclpy internals this needs live in
rclpy_private, which also decides when not to use the loop at all.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import (
    ConditionReachedException,
    Executor,
    ExternalShutdownException,
    ShutdownException,
    TimeoutException,
)
from rclpy.guard_condition import GuardCondition
from rclpy.node import Node
from rclpy.subscription import Subscription

from improper_ros.nodes.rclpy_private import (
    EntityWaitSet,
    call_timer,
    clock_subscription,
    deliver,
    reception_ns,
    take,
)


class HotPathGroup(MutuallyExclusiveCallbackGroup):
    """Entities served by a HotPathLoop once one claims the group; until then (a node spun by a
    plain rclpy executor, e.g. in someone else's script) an ordinary mutually exclusive group."""

    def __init__(self, batch_period: float = 0.0) -> None:
        super().__init__()
        self.claimed = False
        self.on_change: Callable[[], None] | None = None  # the loop's wake-up
        self.batch_period = batch_period
        self.polled: set[Subscription] = set()

    def poll(self, subscription: Subscription) -> Subscription:
        """Serve `subscription` only when the node calls take_polled, not on every message (a
        controller that reads the newest odometry at its own rate need not wake for each one).
        Unclaimed, the executor still serves it on arrival, so the node works either way."""
        self.polled.add(subscription)
        return subscription

    def take_polled(self, *subscriptions: Subscription) -> None:
        """Run the callbacks of polled subscriptions on every message waiting in them, across them in
        the order they were received, as on arrival (call it from a callback of this group: the loop's
        lock is held)."""
        if not self.claimed:
            return  # an executor serves them on arrival
        for subscription, taken in take_in_order(subscriptions):
            deliver(subscription, taken)

    def add_entity(self, entity: Any) -> None:
        super().add_entity(entity)
        if self.on_change is not None:
            self.on_change()  # a controller added at run time is waited on at once, not after a timeout

    def can_execute(self, entity: Any) -> bool:
        return not self.claimed and super().can_execute(entity)

    def beginning_execution(self, entity: Any) -> bool:
        return not self.claimed and super().beginning_execution(entity)


def take_in_order(subscriptions: Sequence[Subscription]) -> list[tuple[Subscription, tuple]]:
    """Every message waiting in `subscriptions`, across them in the order the middleware received them."""
    batch = []
    for i, subscription in enumerate(subscriptions):
        while (taken := take(subscription)) is not None:
            batch.append((reception_ns(taken), i, subscription, taken))
    batch.sort(key=lambda item: item[:2])  # stable: one subscription's messages keep their order
    return [(subscription, taken) for _, _, subscription, taken in batch]


def enable_hot_path(node: Node, batch_period: float = 0.0) -> HotPathGroup:
    """Give `node` the group and lock node_main.run_node looks for; pass the group as callback_group.

    batch_period > 0 (for a node off the lock-step path, such as the recorder): the loop serves the
    group at most once per period and then takes every message waiting, instead of waking once per
    message; messages wait in their subscription's queue (its QoS depth) meanwhile.
    """
    node.hot_path = HotPathGroup(batch_period)
    node.callback_lock = threading.Lock()
    return node.hot_path


class HotPathLoop:
    """Waits on the node's HotPathGroup subscriptions and timers only and runs their callbacks inline."""

    def __init__(self, node: Node, group: HotPathGroup, lock: threading.Lock) -> None:
        self.node = node
        self.group = group
        self.lock = lock
        # lets another thread end a wait early (a subscription was added, or shutdown)
        self.wake = GuardCondition(callback=None, callback_group=None, context=node.context)
        group.on_change = self.wake.trigger
        group.claimed = True
        self.waiter = EntityWaitSet(node.context)
        self._served_at = 0.0
        self._claim_clock()  # before the executor's thread first waits on it

    def _claim_clock(self) -> None:
        """rclpy's /clock subscription into the group (made again if use_sim_time is set anew), with its
        QoS event handlers: left in the executor's wait set, they woke it (Fast DDS) on every clock
        message with nothing to do, which cost more than the clock itself."""
        clock = clock_subscription(self.node)
        if clock is not None and clock.callback_group is not self.group:
            for entity in (clock, *clock.event_handlers):
                entity.callback_group = self.group
                self.group.add_entity(entity)

    def spin_once(self, timeout_sec: float) -> None:
        self._claim_clock()
        polled = self.group.polled
        subscriptions = tuple(s for s in self.node.subscriptions if s.callback_group is self.group and s not in polled)
        timers = tuple(t for t in self.node.timers if t.callback_group is self.group and not t.is_canceled())
        batch = self.group.batch_period
        if batch:
            time.sleep(max(0.0, min(timeout_sec, self._served_at + batch - time.monotonic())))
        ready, due = self.waiter.wait(subscriptions, timers, self.wake, timeout_sec)
        if batch:
            self._deliver_batch(ready)
            self._served_at = time.monotonic()
        else:
            for subscription in ready:  # one message per ready subscription per wait, as the executor does
                taken = take(subscription)
                if taken is not None:
                    with self.lock:
                        deliver(subscription, taken)
        for timer in due:
            if call_timer(timer):
                with self.lock:
                    timer.callback()

    def _deliver_batch(self, ready: list) -> None:
        """Every message waiting in the ready subscriptions, across them in the order they were received
        (a recorder then writes its bag in time order, as it would message by message)."""
        for subscription, taken in take_in_order(ready):
            with self.lock:
                deliver(subscription, taken)

    def destroy(self) -> None:
        self.group.on_change = None
        self.group.claimed = False
        self.wake.destroy()


class ColdPathThread(threading.Thread):
    """Serves the executor's entities (services, parameters, timers) under the hot path's lock."""

    def __init__(self, executor: Executor, lock: threading.Lock) -> None:
        super().__init__(name="cold_path", daemon=True)
        self.executor = executor
        self.lock = lock
        self.error: BaseException | None = None
        self._stopping = threading.Event()

    def run(self) -> None:
        try:
            while not self._stopping.is_set():
                try:
                    # no timeout: each timed-out wait would build a new generator and Timer under the GIL;
                    # stop() wakes the wait through executor.shutdown()
                    handler, _, _ = self.executor.wait_for_ready_callbacks()
                except (TimeoutException, ConditionReachedException):
                    continue
                except (ShutdownException, ExternalShutdownException):
                    return
                with self.lock:
                    handler()
                if handler.exception() is not None:
                    raise handler.exception()
        except BaseException as error:  # noqa: BLE001 - handed to the main thread, which re-raises
            self.error = error

    def stop(self) -> None:
        self._stopping.set()
        self.executor.shutdown(timeout_sec=1.0)
        self.join(timeout=2.0)
