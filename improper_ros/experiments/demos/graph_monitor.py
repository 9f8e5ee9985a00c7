"""The demo's own node on its graph: it starts the simulator once the recorder is ready, and lets the
recorder drain before anything is stopped.

How a demo runs its graph so that the bag holds every message (the rule the report checks,
evaluate/recording_check.py):

1. Start the recorder, the controllers, the mixer and the simulator, the simulator with
   `paused:=true` (nodes/start_gate.py): it publishes nothing yet.
2. `wait_for_recorder`: until the recorder's /diagnostics status says `ready` (every requested
   topic subscribed and matched to every publisher the graph shows; nodes/recorder_node.py), then
   WRITERS_SETTLE seconds for the writers to match the recorder's readers in turn.
3. `unpause`: set the simulator's `paused` to false. Before its first message it also waits
   until its own publishers have matched every subscription the graph shows. Everything any node
   publishes on a recorded topic from then on is counted.
4. The simulator finishes (stop_after / max_steps) and publishes its final status (its own
   counts). Sim-time nodes get no more clock or state, so they publish no more on the recorded
   topics, except answers to the last state already on their way.
5. `drain`: until a recorder status shows, on every topic the simulator counts, as
   many messages as the simulator sent, nothing missing by the writers' sequence numbers on any
   topic, and the same counts as the status before on every topic with one writer (one status
   period with nothing new), or at most `timeout` seconds. Only then are the other nodes stopped, the recorder last.

/diagnostics itself (every node's status, published until each one stops) is not counted: it
has several writers, whose messages the recorder cannot tell apart.

The mixer's tick count (for progress bars) comes from its status too: one message per tick
through an executor in this process would take CPU from the graph it reports on.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from improper_ros.bag.accounting import PUBLISHED, RECORDER_STATUS, SIMULATOR_STATUS

RECORDER_READY_TIMEOUT = 60.0  # s: a loaded 2-core machine discovers a dozen topics in a few
DRAIN_TIMEOUT = 10.0  # s: the recorder catches up in well under one status period when it can
STATUS_PERIOD = 0.5  # s between the recorder's statuses: the drain takes two of them
# s after the recorder is ready before the simulator is un-paused: the recorder has matched every writer,
# but a writer matches the recorder's reader only when the reader's announcement reaches it, and what it
# publishes before is not sent to the recorder. The simulator waits for its own writers (start_gate.py);
# the mixer's and the controllers' first messages answer its first state, so this is their time. In a
# loaded CI run the mixer's first 2 ticks (mixer/selected sequence numbers 1-2) were not recorded.
WRITERS_SETTLE = 1.0


def recorder_args(topics: Sequence[str], bag: Path, storage: str = "mcap") -> list[str]:
    """The recorder's --ros-args for a demo: its topics and bag, quick discovery and statuses."""
    return ["-p", f"topics:=[{', '.join(topics)}]", "-p", f"output:={bag}", "-p", f"storage:={storage}",
            "-p", "discovery_period:=0.2", "-p", f"status_period:={STATUS_PERIOD}"]


class GraphMonitor:
    """Listens to /diagnostics on `domain_id` from its own rclpy context and thread."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from improper_ros.nodes.mixer_diagnostics import STATUS_NAME as mixer_status

        self._names = {mixer_status: "mixer", RECORDER_STATUS: "recorder", SIMULATOR_STATUS: "simulator"}
        self.count = 0  # the mixer's ticks
        self.recorder: list[tuple[float, dict[str, str], str]] = []  # (received, values, message), newest last
        self.simulator: dict[str, str] | None = None  # the newest simulator status' values
        self._changed = threading.Condition()
        self._context = rclpy.Context()
        # no rclpy signal handlers here: Ctrl-C must reach the demo as KeyboardInterrupt so that it
        # stops every node it started (rclpy's handler would only shut this context down)
        rclpy.init(context=self._context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self._node = rclpy.create_node("demo_monitor", context=self._context)
        self._node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 100)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _on_diagnostics(self, msg: Any) -> None:
        now = time.monotonic()
        for status in msg.status:
            values = {v.key: v.value for v in status.values}
            role = self._names.get(status.name)
            with self._changed:
                if role == "mixer":
                    with contextlib.suppress(ValueError):  # "123" or, once learning, "123.0"
                        self.count = max(self.count, int(float(values.get("ticks", ""))))
                elif role == "recorder":
                    self.recorder = [*self.recorder[-1:], (now, values, status.message)]
                elif role == "simulator":
                    self.simulator = values
                self._changed.notify_all()

    def _wait(self, condition: Any, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        with self._changed:
            while not condition():
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._changed.wait(min(left, 0.2))
        return True

    def wait_for_recorder(self, timeout: float = RECORDER_READY_TIMEOUT) -> None:
        """Until the recorder says it is ready; TimeoutError saying what it still waits for."""
        if not self._wait(lambda: bool(self.recorder) and self.recorder[-1][1].get("ready") == "true", timeout):
            said = self.recorder[-1][2] if self.recorder else "no status from the recorder"
            raise TimeoutError(f"the recorder was not ready after {timeout:.0f} s: {said}")
        time.sleep(WRITERS_SETTLE)

    def unpause(self, node_name: str, timeout: float = 30.0) -> None:
        """Set `paused` false on the simulator `node_name` (its parameter service)."""
        from rclpy.parameter import Parameter
        from rclpy.parameter_client import AsyncParameterClient

        client = AsyncParameterClient(self._node, node_name)
        if not client.wait_for_services(timeout_sec=timeout):
            raise TimeoutError(f"{node_name} offers no parameter services after {timeout:.0f} s")
        future = client.set_parameters([Parameter("paused", value=False)])
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.02)
        results = future.result().results if future.done() else None
        if not results or not results[0].successful:
            raise RuntimeError(f"could not un-pause {node_name}: {results[0].reason if results else 'no answer'}")

    def drain(self, timeout: float = DRAIN_TIMEOUT) -> bool:
        """Step 5 of the module docstring; False (and a warning) when `timeout` ran out first."""
        if self._wait(self._drained, timeout):
            return True
        said = self.recorder[-1][2] if self.recorder else "no status from the recorder"
        print(f"warning: the recorder had not caught up after {timeout:.0f} s ({said}); "
              "the report counts what the bag lost", file=sys.stderr)
        return False

    def _drained(self) -> bool:
        if self.simulator is None or self.simulator.get("phase") != "finished" or len(self.recorder) < 2:
            return False
        (_, before, _), (_, latest, _) = self.recorder
        # topics the recorder can account for (one writer); /diagnostics goes on as long as anyone runs
        checked = [key.removeprefix("missing ") for key, value in latest.items()
                   if key.startswith("missing ") and value != "none"]
        if any(latest[f"missing {topic}"] != "0" for topic in checked):
            return False
        if any(latest.get(f"recorded {topic}") != before.get(f"recorded {topic}") for topic in checked):
            return False
        for key, sent in self.simulator.items():
            topic = key.removeprefix(PUBLISHED)
            if key.startswith(PUBLISHED) and f"recorded {topic}" in latest and latest[f"recorded {topic}"] != sent:
                return False
        return True

    def _spin(self) -> None:
        with contextlib.suppress(Exception):
            self._executor.spin()

    def close(self) -> None:
        self._executor.shutdown()
        self._node.destroy_node()
        self._context.try_shutdown()
        self._thread.join(timeout=2.0)
