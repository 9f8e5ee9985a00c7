"""A lean loop for a node's per-tick subscriptions, beside rclpy's executor for the rest.

rclpy's SingleThreadedExecutor rebuilds its wait set from every entity of the
node (about 20 for the mixer: parameter services, ~/save, ~/reset, timers,
lock topics) and wraps each callback in a Task, once per callback. The
mixer serves 1 + M + 1 messages per lock-step tick (state, M answers,
reward), so that overhead, not the mixer's own work, set its latency and
loop rate (measured: 65 us of Python work per tick against a loop period of
about 700 us).

Here the subscriptions a node puts in its `HotPathGroup` are never seen by
the executor (the group's `can_execute` is False). `HotPathLoop.spin_once`
waits on just those subscriptions and calls their callbacks directly, one
message per ready subscription per wait, as the executor does. The executor
serves everything else on a background thread (`ColdPathThread`); a lock
shared by both means callbacks still never run concurrently, so node code
stays single-threaded in effect.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from contextlib import ExitStack
from typing import Any

from rclpy.callback_groups import CallbackGroup
from rclpy.exceptions import InvalidHandle
from rclpy.executors import (
    ConditionReachedException,
    Executor,
    ExternalShutdownException,
    ShutdownException,
    TimeoutException,
)
from rclpy.guard_condition import GuardCondition
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.subscription import Subscription


class HotPathGroup(CallbackGroup):
    """Subscriptions served by a HotPathLoop, never by an rclpy executor."""

    def __init__(self) -> None:
        super().__init__()
        self.on_change: Callable[[], None] | None = None  # the loop's wake-up

    def add_entity(self, entity: Any) -> None:
        super().add_entity(entity)
        if self.on_change is not None:
            self.on_change()  # a controller added at run time is waited on at once, not after a timeout

    def can_execute(self, entity: Any) -> bool:
        return False

    def beginning_execution(self, entity: Any) -> bool:
        return False

    def ending_execution(self, entity: Any) -> None:
        pass


def enable_hot_path(node: Node) -> HotPathGroup:
    """Give `node` the group and lock node_main.run_node looks for; pass the group as callback_group."""
    node.hot_path = HotPathGroup()
    node.callback_lock = threading.Lock()
    return node.hot_path


class HotPathLoop:
    """Waits on the node's HotPathGroup subscriptions only and runs their callbacks inline."""

    def __init__(self, node: Node, group: HotPathGroup, lock: threading.Lock) -> None:
        self.node = node
        self.group = group
        self.lock = lock
        # lets another thread end a wait early (a subscription was added, or shutdown)
        self.wake = GuardCondition(callback=None, callback_group=None, context=node.context)
        group.on_change = self.wake.trigger
        self._cached: tuple[tuple[Subscription, ...], Any] | None = None

    def _wait_set(self, subscriptions: tuple[Subscription, ...]) -> Any:
        if self._cached is None or self._cached[0] != subscriptions:
            wait_set = _rclpy.WaitSet(len(subscriptions), 1, 0, 0, 0, 0, self.node.context.handle)
            self._cached = (subscriptions, wait_set)
        return self._cached[1]

    def spin_once(self, timeout_sec: float) -> None:
        subscriptions = tuple(s for s in self.node.subscriptions if s.callback_group is self.group)
        with ExitStack() as in_use:
            # entering a handle defers its destruction (a controller removed meanwhile) past the wait
            live = []
            for subscription in subscriptions:
                try:
                    in_use.enter_context(subscription.handle)
                    live.append(subscription)
                except InvalidHandle:
                    pass
            in_use.enter_context(self.wake.handle)
            in_use.enter_context(self.node.context.handle)
            wait_set = self._wait_set(tuple(live))
            wait_set.clear_entities()
            for subscription in live:
                wait_set.add_subscription(subscription.handle)
            wait_set.add_guard_condition(self.wake.handle)
            wait_set.wait(int(timeout_sec * 1e9))
            ready = set(wait_set.get_ready_entities("subscription"))
            ready_subscriptions = [s for s in live if s.handle.pointer in ready]
        for subscription in ready_subscriptions:
            self._take_and_call(subscription)

    def _take_and_call(self, subscription: Subscription) -> None:
        try:
            with subscription.handle:
                taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
        except InvalidHandle:
            return  # destroyed since the wait
        if taken is None:
            return
        with self.lock:
            if subscription._callback_type is Subscription.CallbackType.MessageOnly:
                subscription.callback(taken[0])
            else:
                subscription.callback(*taken)

    def destroy(self) -> None:
        self.group.on_change = None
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
                    handler, _, _ = self.executor.wait_for_ready_callbacks(timeout_sec=0.1)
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
