"""Every use of rclpy's private API, in one module, behind a version check.

The lean loop (hot_path.HotPathLoop) needs what rclpy keeps to itself: a
wait set over chosen subscriptions and timers (the pybind11 `WaitSet`),
taking one message straight from a subscription's handle, calling a timer
through its handle, whether a subscription's callback wants the message
info, and the /clock subscription rclpy's TimeSource makes under
use_sim_time. These internals change between rclpy
releases without notice, so they are used only on the rclpy versions they
were checked on (`CHECKED_VERSIONS`, Jazzy's 7.1 series, as the pinned
ros-jazzy-rclpy wheels install it). On any other version, when one of them
is missing, or with IMPROPER_ROS_EXECUTOR=plain, `lean_loop_unavailable()`
names the reason and node_main spins the node with the plain
SingleThreadedExecutor instead: slower, but every node still works.
"""

from __future__ import annotations

import os
import re
from contextlib import ExitStack
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

from rclpy.exceptions import InvalidHandle
from rclpy.guard_condition import GuardCondition
from rclpy.subscription import Subscription
from rclpy.timer import Timer

try:
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

    RCLError: type[Exception] = _rclpy.RCLError
except (ImportError, AttributeError):  # pragma: no cover - only on an rclpy that moved its internals
    _rclpy = None
    RCLError = RuntimeError

# rclpy major.minor series whose private API below was read and tested (Jazzy)
CHECKED_VERSIONS = ("7.1",)
FORCE_PLAIN = "IMPROPER_ROS_EXECUTOR"  # =plain: never use the lean loop


def rclpy_version() -> str | None:
    """The installed rclpy's version: the ros-rclpy wheel's, else rclpy's package.xml (a full ROS install)."""
    try:
        return metadata.version("ros-rclpy")
    except metadata.PackageNotFoundError:
        pass
    try:
        from ament_index_python.packages import get_package_share_directory

        package_xml = Path(get_package_share_directory("rclpy")) / "package.xml"
        match = re.search(r"<version>\s*([^<\s]+)\s*</version>", package_xml.read_text())
        return match.group(1) if match else None
    except Exception:  # noqa: BLE001 - any failure means "unknown", which the check reports
        return None


@cache
def _api_problem(version: str | None) -> str | None:
    if version is None:
        return "rclpy version unknown"
    if not any(version == v or version.startswith(v + ".") for v in CHECKED_VERSIONS):
        return f"rclpy {version} is not a checked version ({', '.join(CHECKED_VERSIONS)}.x)"
    needed = {
        "rclpy_implementation": _rclpy,
        "WaitSet.get_ready_entities": getattr(getattr(_rclpy, "WaitSet", None), "get_ready_entities", None),
        "Subscription.take_message": getattr(getattr(_rclpy, "Subscription", None), "take_message", None),
        "WaitSet.add_timer": getattr(getattr(_rclpy, "WaitSet", None), "add_timer", None),
        "Timer.call_timer": getattr(getattr(_rclpy, "Timer", None), "call_timer", None),
        "Subscription.CallbackType": getattr(Subscription, "CallbackType", None),
    }
    missing = [name for name, found in needed.items() if found is None]
    return f"rclpy {version} lacks {', '.join(missing)}" if missing else None


def parameter_overrides(node: Any) -> dict:
    """The --params-file / -p overrides rclpy keeps for declare_parameter to read (a private dict, mutable)."""
    return node._parameter_overrides


def plain_executor_forced() -> bool:
    """IMPROPER_ROS_EXECUTOR=plain: the user (or a test) turned the lean loop off."""
    return os.environ.get(FORCE_PLAIN, "") == "plain"


def lean_loop_unavailable() -> str | None:
    """Why the lean loop must not be used here (None: it may)."""
    if plain_executor_forced():
        return f"{FORCE_PLAIN}=plain"
    return _api_problem(rclpy_version())


class EntityWaitSet:
    """Waits on chosen subscriptions and timers plus one guard condition; reused while they stay the same.

    A timer on a ROS clock under use_sim_time is ready when /clock has moved past its next call: rcl
    triggers the timer's own guard condition on that time jump, which the wait set holds with it."""

    def __init__(self, context: Any) -> None:
        self.context = context
        self._cached: tuple[tuple[Any, ...], Any] | None = None

    def _wait_set(self, subscriptions: tuple[Subscription, ...], timers: tuple[Timer, ...]) -> Any:
        key = (*subscriptions, *timers)
        if self._cached is None or self._cached[0] != key:
            wait_set = _rclpy.WaitSet(len(subscriptions), 1, len(timers), 0, 0, 0, self.context.handle)
            self._cached = (key, wait_set)
        return self._cached[1]

    def wait(self, subscriptions: tuple[Subscription, ...], timers: tuple[Timer, ...], wake: GuardCondition,
             timeout_sec: float) -> tuple[list[Subscription], list[Timer]]:
        """The subscriptions with a message and the timers due after at most timeout_sec (a wake trigger
        ends it early)."""
        with ExitStack() as in_use:
            # entering a handle defers its destruction (an entity removed meanwhile) past the wait
            live_subscriptions, live_timers = [], []
            for entities, live in ((subscriptions, live_subscriptions), (timers, live_timers)):
                for entity in entities:
                    try:
                        in_use.enter_context(entity.handle)
                        live.append(entity)
                    except InvalidHandle:
                        pass
            in_use.enter_context(wake.handle)
            in_use.enter_context(self.context.handle)
            wait_set = self._wait_set(tuple(live_subscriptions), tuple(live_timers))
            wait_set.clear_entities()
            for subscription in live_subscriptions:
                wait_set.add_subscription(subscription.handle)
            for timer in live_timers:
                wait_set.add_timer(timer.handle)
            wait_set.add_guard_condition(wake.handle)
            wait_set.wait(int(timeout_sec * 1e9))
            ready = set(wait_set.get_ready_entities("subscription"))
            due = set(wait_set.get_ready_entities("timer")) if live_timers else set()
            return ([s for s in live_subscriptions if s.handle.pointer in ready],
                    [t for t in live_timers if t.handle.pointer in due])


def call_timer(timer: Timer) -> bool:
    """Mark a due timer as called (its next period starts), as the executor does before its callback;
    False when it is not due after all (cancelled, or destroyed since the wait)."""
    try:
        with timer.handle:
            if not timer.handle.is_timer_ready():
                return False
            timer.handle.call_timer()
            return True
    except (InvalidHandle, RCLError):
        return False


def clock_subscription(node: Any) -> Subscription | None:
    """The /clock subscription rclpy's TimeSource made for `node` under use_sim_time (None without it)."""
    time_source = getattr(node, "_time_source", None)
    return getattr(time_source, "_clock_sub", None)


def take(subscription: Subscription) -> tuple | None:
    """One message (bytes for a raw subscription) and its info, or None if none was there."""
    try:
        with subscription.handle:
            return subscription.handle.take_message(subscription.msg_type, subscription.raw)
    except InvalidHandle:
        return None  # destroyed since the wait


def reception_ns(taken: tuple) -> int:
    """When the middleware received what take() returned (system clock, ns)."""
    return taken[1]["received_timestamp"]


def deliver(subscription: Subscription, taken: tuple) -> None:
    """Run the subscription's callback on what take() returned, with or without the message info."""
    if subscription._callback_type is Subscription.CallbackType.MessageOnly:
        subscription.callback(taken[0])
    else:
        subscription.callback(*taken)
