"""One `main()` for every node: init, build, spin, shut down cleanly.

ros2/demos style (KeyboardInterrupt and ExternalShutdownException end the
spin; destroy_node and try_shutdown in finally), plus what every node here
needs: a node whose parameters are invalid exits with the reason and code 2
instead of a traceback.

The executor is the SingleThreadedExecutor. rclpy's experimental
EventsExecutor would avoid rebuilding the wait set per callback, but in the
Jazzy wheels measured here it spins at full CPU without running callbacks and
ignores SIGINT; IMPROPER_ROS_EXECUTOR=events selects it for experiments.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node


def make_executor():
    """SingleThreadedExecutor, or the EventsExecutor with IMPROPER_ROS_EXECUTOR=events."""
    if os.environ.get("IMPROPER_ROS_EXECUTOR", "single") == "events":
        try:
            from rclpy.experimental import EventsExecutor

            return EventsExecutor()
        except ImportError:
            pass
    return SingleThreadedExecutor()


def run_node(
    make_node: Callable[[], Node],
    args: list[str] | None = None,
    before_destroy: Callable[[Node], None] | None = None,
    done: Callable[[Node], bool] | None = None,
) -> None:
    """Spin make_node() until shutdown, or until done(node) is true (a simulator that finished)."""
    rclpy.init(args=args)
    try:
        node = make_node()
    except ValueError as error:
        print(f"[FATAL] {error}", file=sys.stderr)
        rclpy.try_shutdown()
        sys.exit(2)
    executor = make_executor()
    executor.add_node(node)
    try:
        while rclpy.ok() and not (done is not None and done(node)):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        # a signal can invalidate the context while the executor builds its wait set: that is a shutdown
        if rclpy.ok():
            raise
    finally:
        if before_destroy is not None:
            before_destroy(node)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
