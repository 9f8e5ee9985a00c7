"""Republish a rosbag2 bag on ROS 2 with its original timing, without ``ros2 bag play``.

Messages go out as the stored CDR bytes (rclpy publishes ``bytes`` as
serialised data), so any type whose Python class can be imported replays
without deserialisation. Message ``k`` is published at
``start + (t_k - t_0) / rate`` on the wall clock; with ``clock`` a
``rosgraph_msgs/Clock`` carrying the bag time goes out before each message,
so nodes with ``use_sim_time`` follow the bag.

Run as a node::

    python -m improper_ros.nodes.replay_node --ros-args -p bag:=runs/bag1 -p rate:=4.0

or in-process: ``play(path, rate=4.0, stop_event=event)`` (also what
``improper-ros bag play`` runs). Publishers are reliable, keep-last 1000,
volatile; ``start_delay`` gives subscribers time to be discovered first.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import rclpy
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock

from improper_ros.bag.errors import BagError
from improper_ros.bag.reader import bag_info, read_raw
from improper_ros.nodes.checked_parameters import CheckedParameters
from improper_ros.nodes.executable_help import answer_help
from improper_ros.nodes.node_main import ignore_stop_signals, install_stop_request
from improper_ros.nodes.parameter_declaration import declare
from improper_ros.nodes.recorder_node import message_class
from improper_ros.nodes.startup_errors import build_or_exit, exit_fatal, init_or_exit

REPLAY_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


class ReplayNode(CheckedParameters, Node):
    """Publishes a bag's messages, timed by their stored timestamps."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__("replay", **node_options)
        declare(self, "bag", "", "bag to play", check=_bag_problem, constraints="an existing bag folder or file")
        declare(self, "rate", 1.0, "speed factor", [FloatingPointRange(from_value=1e-6, to_value=1e6)])
        self.declare_parameter("clock", False, ParameterDescriptor(description="publish /clock"))
        self._topics = self.declare_parameter(
            "topics",
            Parameter.Type.STRING_ARRAY,
            ParameterDescriptor(description="topics to play; unset plays all"),
        )
        self._remaps = self.declare_parameter(
            "remaps",
            Parameter.Type.STRING_ARRAY,
            ParameterDescriptor(description="FROM:=TO topic renames"),
        )
        self.declare_parameter("loop", False, ParameterDescriptor(description="play repeatedly"))
        seconds = [FloatingPointRange(from_value=0.0, to_value=3600.0)]
        declare(self, "start_delay", 0.0, "seconds to wait before playing", seconds)
        self._publishers_by_topic: dict[str, Any] = {}
        self._clock_publisher = None

    def play(self, stop_event: threading.Event | None = None) -> int:
        """Play the bag (repeatedly if ``loop``); returns the number of messages published."""
        stop_event = stop_event or threading.Event()
        path = Path(self.get_parameter("bag").value)
        rate = float(self.get_parameter("rate").value)
        if rate <= 0:
            raise ValueError("rate must be positive")
        topics = self._topics.value or None  # None when unset: get_parameter would raise
        remaps = _parse_remaps(self._remaps.value or [])
        self._advertise(path, topics, remaps, bool(self.get_parameter("clock").value))
        stop_event.wait(float(self.get_parameter("start_delay").value))
        published = 0
        while not stop_event.is_set() and self.context.ok():
            published += self._play_once(path, topics, remaps, rate, stop_event)
            if not self.get_parameter("loop").value:
                break
        return published

    def _advertise(self, path: Path, topics: list[str] | None, remaps: dict[str, str], clock: bool) -> None:
        wanted = None if topics is None else {"/" + t.lstrip("/") for t in topics}
        for name, topic in bag_info(path)["topics"].items():
            name = "/" + name.lstrip("/")
            if wanted is not None and name not in wanted:
                continue
            try:
                message_type = message_class(topic["type"])
            except (ImportError, AttributeError, ValueError) as error:
                self.get_logger().warning(f"not playing {name} ({topic['type']}): {error}")
                continue
            self._publishers_by_topic[name] = self.create_publisher(message_type, remaps.get(name, name), REPLAY_QOS)
        if clock:
            self._clock_publisher = self.create_publisher(Clock, "/clock", 10)

    def _play_once(
        self,
        path: Path,
        topics: list[str] | None,
        remaps: dict[str, str],
        rate: float,
        stop_event: threading.Event,
    ) -> int:
        first_stamp, start, published = None, time.monotonic(), 0
        for raw in read_raw(path, topics):
            publisher = self._publishers_by_topic.get("/" + raw.topic.lstrip("/"))
            if publisher is None:
                continue
            first_stamp = raw.timestamp_ns if first_stamp is None else first_stamp
            due = start + (raw.timestamp_ns - first_stamp) / 1e9 / rate
            if stop_event.wait(max(0.0, due - time.monotonic())) or not self.context.ok():
                break
            if self._clock_publisher is not None:
                clock = Clock()
                clock.clock.sec, clock.clock.nanosec = divmod(raw.timestamp_ns, 1_000_000_000)
                self._clock_publisher.publish(clock)
            publisher.publish(raw.data)
            published += 1
        return published


def _bag_problem(path: str) -> str | None:
    if not path:
        return "no bag given"
    return None if Path(path).exists() else "no such file or folder"


def _parse_remaps(remaps: Iterable[str] | dict[str, str]) -> dict[str, str]:
    if isinstance(remaps, dict):
        return remaps
    mapping = {}
    for remap in remaps:
        source, _, target = remap.partition(":=")
        mapping["/" + source.lstrip("/")] = "/" + target.lstrip("/")
    return mapping


def play(
    path: Path | str,
    rate: float = 1.0,
    publish_clock: bool = False,
    topics: Iterable[str] | None = None,
    remaps: dict[str, str] | None = None,
    loop: bool = False,
    start_delay: float = 0.5,
    stop_event: threading.Event | None = None,
) -> int:
    """Play a bag in the calling thread with its own rclpy context; returns messages published."""
    context = Context()
    rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    overrides = [
        Parameter("bag", value=str(path)),
        Parameter("rate", value=float(rate)),
        Parameter("clock", value=bool(publish_clock)),
        Parameter("loop", value=bool(loop)),
        Parameter("start_delay", value=float(start_delay)),
    ]
    topic_list = [t for t in (topics or []) if t]
    if topic_list:
        overrides.append(Parameter("topics", value=topic_list))
    remap_list = [f"{source}:={target}" for source, target in (remaps or {}).items()]
    if remap_list:
        overrides.append(Parameter("remaps", value=remap_list))
    node = None
    try:
        node = ReplayNode(context=context, parameter_overrides=overrides)
        return node.play(stop_event)
    finally:
        if node is not None:
            node.destroy_node()
        context.try_shutdown()


def main(args: list[str] | None = None) -> None:
    answer_help("replay", args)  # before rclpy.init: --help starts nothing
    init_or_exit(args, signal_handler_options=SignalHandlerOptions.NO)
    stop = install_stop_request()  # SIGINT ends play() between messages; see node_main
    node = build_or_exit(ReplayNode)
    try:
        node.play(stop)
    except BagError as error:
        # a bag that exists but cannot be read: the same one line as any other bad start-up value
        exit_fatal(str(node.parameter_error("bag", error.problem, "a readable rosbag2 bag")))
    except ExternalShutdownException:
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        if stop.is_set():
            ignore_stop_signals()


if __name__ == "__main__":
    main()
