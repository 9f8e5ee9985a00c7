"""A simulator's own count of what it published, and the /diagnostics status that carries it.

The report compares a bag with these counts (evaluate/recording_check.py): a
recorder's sequence-number accounting (bag/accounting.py) cannot see messages
published after the newest one it received, the publisher's count can. The
status also carries the simulator's own clock: sim seconds run and wall
seconds taken, from its first publication to now (or to its finish).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile, ReliabilityPolicy

from improper_ros.bag.accounting import PUBLISHED, SIMULATOR_STATUS

# For a publisher whose every message a recorder must hold: a reliable writer repairs a sample lost on
# the way (a reader starved of CPU, a full shared-memory queue) only while the sample is still in its
# keep-last history. 10,000 (as the mixer's outputs) is over 10 s of these topics at the lock-step
# demos' rates (with 1,000, a CI run's cartpole recorder, lagging on a loaded machine, missed 10 of a
# controller's 15,984 commands); a reader's own depth still decides what it keeps, so a controller
# reading with depth 1 sees nothing older.
RECORDED_QOS = QoSProfile(depth=10_000, reliability=ReliabilityPolicy.RELIABLE)


class CountedPublisher:
    """A publisher that counts what it publishes."""

    __slots__ = ("publisher", "count")

    def __init__(self, publisher: Publisher) -> None:
        self.publisher = publisher
        self.count = 0

    @classmethod
    def create(cls, node: Node, message_type: Any, topic: str, qos: QoSProfile | int) -> CountedPublisher:
        return cls(node.create_publisher(message_type, topic, qos))

    @property
    def topic(self) -> str:
        return self.publisher.topic_name

    def publish(self, msg: Any) -> None:
        self.publisher.publish(msg)
        self.count += 1


def simulator_status(node_name: str, publishers: Sequence[CountedPublisher], phase: str,
                     extra: Mapping[str, Any]) -> DiagnosticStatus:
    """phase: waiting (for its start), paused, running or finished; extra: sim_seconds, wall_seconds..."""
    values = [KeyValue(key="phase", value=phase)]
    values += [KeyValue(key=f"{PUBLISHED}{p.topic}", value=str(p.count)) for p in publishers]
    values += [KeyValue(key=key, value=str(value)) for key, value in extra.items()]
    level = DiagnosticStatus.OK if phase in ("running", "finished") else DiagnosticStatus.WARN
    return DiagnosticStatus(name=SIMULATOR_STATUS, hardware_id=node_name, level=level, message=phase, values=values)
