"""Record ROS 2 topics into a rosbag2 bag (MCAP or sqlite3) without the ros2 CLI.

The recorder subscribes with ``raw=True`` and stores the CDR bytes untouched
through :class:`~improper_ros.bag.writer.BagWriter`, so it never deserialises
and works for any type whose Python message class can be imported.

Run as a node::

    python -m improper_ros.nodes.recorder_node --ros-args \\
        -p topics:="[state, reward, mixer/probabilities]" -p output:=runs/bag1

or in-process (a thread or a ``multiprocessing.Process``) from a demo::

    stop = threading.Event()
    thread = threading.Thread(target=record, args=(["state", "reward"], "runs/bag1"),
                              kwargs={"stop_event": stop})
    thread.start(); ...; stop.set(); thread.join()   # the bag is closed on return

``record`` uses its own rclpy context, so it does not touch the caller's.

Choices made on purpose:

* QoS: keep-last, depth 10,000 (a burst of 10,000 messages per topic may queue
  while the bag writes), reliable and volatile, except that a topic whose
  publishers all offer best-effort (or all transient-local) is subscribed
  best-effort (or transient-local): a reliable subscription would get nothing
  from a best-effort publisher, and latched status would be missed.
* New topics are discovered every ``discovery_period`` seconds; messages
  published before discovery are not recorded.
* Every recorded topic is served by node_main's lean loop in batches: at
  most every BATCH_PERIOD it takes and writes every message waiting (no
  executor in between, no wake-up per message); discovery and flushes run
  on the executor's thread. The recorder is off the lock-step path, so the
  batching delays no tick.
* Timestamps are the receive time on the node's clock, as ``ros2 bag
  record`` does: the middleware's reception stamp of the message (system
  time, so batching does not shift it), or the node's clock when it runs on
  sim time (``use_sim_time``).
* Nothing lost, and proof of it: each topic's messages are counted against
  the DDS writer's own sequence numbers (bag/accounting.py); the counts go
  into metadata.yaml's custom_data at close, and every ``status_period``
  seconds onto ``/diagnostics`` (status "improper_ros: recorder", hardware_id
  the node's name) with ``ready``: true once every requested topic is
  subscribed and matched to every publisher the graph shows. A simulator
  started paused is un-paused on that (experiments/demos/graph_monitor.py),
  so the bag holds the run from its first message.
* The bag is flushed every ``flush_period`` seconds (default 1 s). A SIGKILL
  loses what arrived since the last flush plus the MCAP footer/metadata.yaml,
  which the reader salvages around; SIGINT/SIGTERM close the bag cleanly.
  Measured (test_recorder_records_topics_over_dds.py, 50 Hz publisher): the
  last salvaged message of a SIGKILLed MCAP recorder was 0.55-0.80 s older
  than the kill, over three runs, at the default 1 s period.
"""

from __future__ import annotations

import importlib
import threading
from collections.abc import Iterable
from functools import partial
from pathlib import Path
from typing import Any

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from improper_ros.bag.accounting import ACCOUNTING_KEY, RECORDER_STATUS, TopicAccount, accounting_json
from improper_ros.bag.errors import BagError
from improper_ros.bag.writer import BagWriter
from improper_ros.nodes.checked_parameters import CheckedParameters
from improper_ros.nodes.hot_path import enable_hot_path
from improper_ros.nodes.node_main import run_node
from improper_ros.nodes.parameter_declaration import declare

RECORD_DEPTH = 10_000  # as its writers keep (nodes/publication_counts.py): over 10 s of a lagging pass
# 5 ms of messages per pass: at 1,500 slots/s, 8 per slot in the queue demo, ~8 per topic, far below the depth
BATCH_PERIOD = 0.005
PERIOD = [FloatingPointRange(from_value=0.001, to_value=3600.0)]
INFINITE_SEC, INFINITE_NSEC = 2147483647, 4294967295  # how rosbag2 writes an infinite duration


def message_class(msgtype: str) -> Any:
    """The rclpy message class for 'pkg/msg/Type' (rosidl_runtime_py if present)."""
    try:
        from rosidl_runtime_py.utilities import get_message

        return get_message(msgtype)
    except ImportError:
        package, interface, name = msgtype.split("/")
        return getattr(importlib.import_module(f"{package}.{interface}"), name)


def _duration(nanoseconds: int) -> dict[str, int]:
    sec, nsec = divmod(nanoseconds, 1_000_000_000)
    if sec > INFINITE_SEC:
        return {"sec": INFINITE_SEC, "nsec": INFINITE_NSEC}
    return {"sec": sec, "nsec": nsec}


def offered_qos_yaml(profiles: Iterable[QoSProfile]) -> str:
    """The publishers' QoS profiles as rosbag2 stores them (YAML list, enum values)."""
    entries = [
        {
            "history": int(q.history),
            "depth": q.depth,
            "reliability": int(q.reliability),
            "durability": int(q.durability),
            "deadline": _duration(q.deadline.nanoseconds),
            "lifespan": _duration(q.lifespan.nanoseconds),
            "liveliness": int(q.liveliness),
            "liveliness_lease_duration": _duration(q.liveliness_lease_duration.nanoseconds),
            "avoid_ros_namespace_conventions": q.avoid_ros_namespace_conventions,
        }
        for q in profiles
    ]
    return yaml.safe_dump(entries, default_flow_style=False).strip() if entries else ""


def subscription_qos(offered: list[QoSProfile]) -> QoSProfile:
    """Reliable keep-last 1000, adapted so every offered profile is compatible."""
    reliability = ReliabilityPolicy.RELIABLE
    if offered and all(q.reliability == ReliabilityPolicy.BEST_EFFORT for q in offered):
        reliability = ReliabilityPolicy.BEST_EFFORT
    durability = DurabilityPolicy.VOLATILE
    if offered and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered):
        durability = DurabilityPolicy.TRANSIENT_LOCAL
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=RECORD_DEPTH,
        reliability=reliability,
        durability=durability,
    )


class RecorderNode(CheckedParameters, Node):
    """Subscribes to the requested (or all) topics and writes their CDR to a bag."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__("recorder", **node_options)
        topics_parameter = self.declare_parameter(
            "topics",
            Parameter.Type.STRING_ARRAY,
            ParameterDescriptor(
                type=ParameterType.PARAMETER_STRING_ARRAY,
                description="topics to record; empty or unset records every topic in the graph",
                read_only=True,
            ),
        )
        declare(
            self, "output", "bag", "bag folder to create", read_only=True,
            check=lambda path: "it exists already; bags are never overwritten" if Path(path).exists() else None,
            constraints="a path that does not exist yet",
        )
        declare(self, "storage", "mcap", "storage plugin", read_only=True, choices=("mcap", "sqlite3"))
        declare(self, "discovery_period", 1.0, "seconds between looks for new topics", PERIOD, read_only=True)
        declare(self, "flush_period", 1.0, "seconds between flushes; bounds what a crash loses", PERIOD, read_only=True)
        declare(self, "status_period", 1.0, "seconds between /diagnostics statuses (readiness, counts)", PERIOD,
                read_only=True)
        wanted = topics_parameter.value or []  # None when unset: get_parameter would raise
        self._wanted = {self.resolve_topic_name(name) for name in wanted if name}
        storage = self.get_parameter("storage").value
        try:
            self.bag = BagWriter(Path(self.get_parameter("output").value), storage=storage).open()
        except BagError as error:
            raise self.parameter_error("output", error.problem, "a folder that can be created") from None
        self._recorded: dict[str, Any] = {}
        self.accounts: dict[str, TopicAccount] = {}
        self.ready = False
        self._lock = threading.Lock()  # writes and flushes may come from different executors
        self.hot_path = enable_hot_path(self, batch_period=BATCH_PERIOD)
        self.status_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        # wall time: a recorder on sim time still reports while the clock stands still (paused, finished)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.get_parameter("discovery_period").value, self.discover, clock=steady)
        self.create_timer(self.get_parameter("flush_period").value, self.flush, clock=steady)
        self.create_timer(self.get_parameter("status_period").value, self.publish_status, clock=steady)
        self.discover()
        self.get_logger().info(f"recording {sorted(self._wanted) or 'all topics'} to {self.bag.path} ({storage})")

    def discover(self) -> None:
        """Subscribe to every wanted topic that appeared in the graph since the last look."""
        for name, types in self.get_topic_names_and_types():
            if name in self._recorded or (self._wanted and name not in self._wanted):
                continue
            msgtype = types[0]
            try:
                message_type = message_class(msgtype)
            except (ImportError, AttributeError, ValueError) as error:
                self.get_logger().warning(f"cannot record {name} ({msgtype}): {error}")
                self._recorded[name] = None  # do not retry every period
                continue
            offered = [info.qos_profile for info in self.get_publishers_info_by_topic(name)]
            if not offered:
                # only subscribers known so far (another recorder, a controller waiting for state): the
                # offered QoS that metadata.yaml stores, and the subscription adapts to, is unknown yet
                continue
            with self._lock:
                self.bag.add_topic(name, msgtype, offered_qos_yaml(offered))
                account = self.accounts[name] = TopicAccount()
            self._recorded[name] = self.create_subscription(
                message_type,
                name,
                partial(self._on_message, name, account),
                subscription_qos(offered),
                raw=True,
                callback_group=self.hot_path,
            )
            self.get_logger().info(f"recording {name} [{msgtype}]")
        self._check_ready()

    def _check_ready(self) -> None:
        """ready: every requested topic subscribed, its subscription matched to every publisher the graph
        shows (recording everything: every topic found so far); said at once when it changes."""
        waiting = self.waiting_for()
        for name, subscription in self._recorded.items():
            if subscription is not None:
                account = self.accounts[name]
                account.writers = max(account.writers, subscription.get_publisher_count())
        if self.ready != (not waiting):
            self.ready = not waiting
            self.get_logger().info("ready: every topic matched" if self.ready else f"waiting for {'; '.join(waiting)}")
            self.publish_status()

    def waiting_for(self) -> list[str]:
        """What keeps the recorder from being ready, one entry per topic."""
        waiting = []
        for name in sorted(self._wanted or self._recorded):
            subscription = self._recorded.get(name)
            if subscription is None:
                waiting.append(f"{name} (no publisher yet)" if name not in self._recorded else f"{name} (type unknown)")
                continue
            matched, shown = subscription.get_publisher_count(), self.count_publishers(name)
            if matched < max(shown, 1):
                waiting.append(f"{name} (matched {matched} of {shown} publishers)")
        return waiting

    def _on_message(self, topic: str, account: TopicAccount, cdr_bytes: bytes, info: dict[str, Any]) -> None:
        clock = self.get_clock()
        # without sim time the node's clock is the system clock, which the reception stamp is on too
        stamp = clock.now().nanoseconds if clock.ros_time_is_active else info["received_timestamp"]
        with self._lock:
            if self.bag is not None:
                self.bag.write(topic, stamp, cdr_bytes)
                account.note(info.get("publication_sequence_number"))

    def publish_status(self) -> None:
        """/diagnostics: ready, and per topic recorded, published (by sequence numbers) and missing."""
        waiting = self.waiting_for()
        values = [KeyValue(key="ready", value=str(not waiting).lower())]
        with self._lock:
            accounts = {name: account.as_dict() for name, account in sorted(self.accounts.items())}
        lost = 0
        for name, account in accounts.items():
            lost += account["missing"] or 0
            values += [KeyValue(key=f"{key} {name}", value=str(account[key]).lower())
                       for key in ("recorded", "published", "missing")]
        status = DiagnosticStatus(name=RECORDER_STATUS, hardware_id=self.get_fully_qualified_name(), values=values)
        status.level = DiagnosticStatus.WARN if waiting or lost else DiagnosticStatus.OK
        problems = ([f"waiting for {'; '.join(waiting)}"] if waiting else []) + ([f"{lost} missing"] if lost else [])
        status.message = "; ".join(problems) or f"recording {len(accounts)} topics"
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.status_pub.publish(array)

    def flush(self) -> None:
        """Push what was recorded so far to disk."""
        with self._lock:
            if self.bag is not None:
                self.bag.flush()

    def close(self) -> None:
        """Close the bag (index, footer, metadata.yaml); idempotent."""
        with self._lock:
            bag, self.bag = self.bag, None
            if bag is None:
                return
            bag.set_custom_data(ACCOUNTING_KEY, accounting_json(self.accounts))
            bag.close()
        lost = {name: a.missing for name, a in sorted(self.accounts.items()) if a.missing}
        self.get_logger().info(
            f"closed {bag.path}: {sum(a.recorded for a in self.accounts.values())} messages; "
            + (f"missing by the writers' sequence numbers: {lost}" if lost else "none missing by the writers' "
               "sequence numbers"))

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()


def record(
    topics: Iterable[str] | None,
    output: Path | str,
    storage: str = "mcap",
    stop_event: threading.Event | None = None,
    discovery_period: float = 0.5,
    flush_period: float = 1.0,
) -> dict[str, int]:
    """Record ``topics`` (None or empty: all) into ``output`` until ``stop_event`` is set.

    Runs in the calling thread with its own rclpy context (uses the
    environment's ROS_DOMAIN_ID); returns messages recorded per topic once the
    bag is closed.
    """
    stop_event = stop_event or threading.Event()
    context = Context()
    rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    overrides = [
        Parameter("output", value=str(output)),
        Parameter("storage", value=storage),
        Parameter("discovery_period", value=float(discovery_period)),
        Parameter("flush_period", value=float(flush_period)),
    ]
    topic_list = [t for t in (topics or []) if t]
    if topic_list:
        overrides.append(Parameter("topics", value=topic_list))
    node = None
    executor = SingleThreadedExecutor(context=context)
    try:
        node = RecorderNode(context=context, parameter_overrides=overrides)
        executor.add_node(node)
        while not stop_event.is_set() and context.ok():
            executor.spin_once(timeout_sec=0.1)
        counts = dict(node.bag.counts) if node.bag is not None else {}
    finally:
        if node is not None:
            node.destroy_node()
        executor.shutdown()
        context.try_shutdown()
    return counts


def main(args: list[str] | None = None) -> None:
    run_node(RecorderNode, args)


if __name__ == "__main__":
    main()
