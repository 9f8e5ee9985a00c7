"""When a simulator may publish: not paused, and, before its first message, its publishers matched.

A DDS publisher delivers only to the subscriptions it has matched; what it
publishes before is lost to them, and a recorder started beside the simulator
then misses the start of the run. So a simulator publishes its first message
(and starts its clock) only when both hold:

- `paused` (a live parameter, default false) is false. While it is true no sim
  time passes and no new state goes out. A demo starts its simulator paused
  and un-pauses it once the recorder says it is ready (experiments/demos/
  graph_monitor.py), as one starts Gazebo paused; by hand:
  `ros2 param set /diffdrive_sim paused false`. Setting it true later pauses a
  running simulator.
- every publisher of the simulator has matched as many subscriptions as the
  graph shows on its topic: the graph learns of a subscription before the
  publisher has matched it. A subscription that never matches (an incompatible
  QoS) would hold the start forever, so after MATCH_WAIT seconds the simulator
  starts anyway and warns, naming the topics.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from rclpy.node import Node
from rclpy.parameter import Parameter

from improper_ros.nodes.parameter_declaration import declare
from improper_ros.nodes.publication_counts import CountedPublisher

MATCH_WAIT = 5.0  # seconds after un-pausing: same-host discovery matches in well under one


class StartGate:
    """Declares `paused` on `node`; `open()` says whether the simulator may publish now and calls
    `on_start` once, just before its first publication."""

    def __init__(self, node: Node, publishers: Sequence[CountedPublisher], on_start: Callable[[], None]) -> None:
        declare(node, "paused", False, "while true no sim time passes and no new state is published; "
                "the first publication also waits until every subscription the graph shows is matched")
        self.node, self.publishers, self.on_start = node, list(publishers), on_start
        self.paused = bool(node.get_parameter("paused").value)
        self.started = False
        self._waiting_since: float | None = None
        node.add_post_set_parameters_callback(self._on_parameters)  # after every check passed

    def _on_parameters(self, parameters: list[Parameter]) -> None:
        for parameter in parameters:
            if parameter.name == "paused":
                self.paused = bool(parameter.value)

    def phase(self) -> str:
        return "paused" if self.paused else ("running" if self.started else "waiting")

    def unmatched(self) -> list[str]:
        """Topics whose publisher has matched fewer subscriptions than the graph shows."""
        found = []
        for publisher in self.publishers:
            matched, shown = publisher.publisher.get_subscription_count(), self.node.count_subscribers(publisher.topic)
            if matched < shown:
                found.append(f"{publisher.topic} ({matched} of {shown})")
        return found

    def open(self) -> bool:
        if self.paused:
            self._waiting_since = None
            return False
        if self.started:
            return True
        now = time.monotonic()
        self._waiting_since = self._waiting_since if self._waiting_since is not None else now
        unmatched = self.unmatched()
        if unmatched and now - self._waiting_since < MATCH_WAIT:
            self.node.get_logger().info(f"waiting until the publishers match: {', '.join(unmatched)}",
                                        throttle_duration_sec=1.0)
            return False
        if unmatched:
            self.node.get_logger().warning(f"starting after {MATCH_WAIT:g} s with subscriptions not matched "
                                           f"(incompatible QoS?): {', '.join(unmatched)}")
        self.started = True
        self.on_start()
        return True
