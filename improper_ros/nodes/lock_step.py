"""What every lock-step simulator does between its steps (queue_sim, cartpole_sim).

A lock-step simulator steps once per command it receives and publishes the next state.
Before its first step it waits for its listeners (and the start gate, start_gate.py); once
running, a state that no command answered within the re-send period goes out again with a new
stamp, so a lost message or a restarted mixer cannot stall the run.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from rclpy.node import Node

from improper_ros.nodes.publication_counts import CountedPublisher
from improper_ros.nodes.start_gate import StartGate


class LockStepSimulator(Node):
    """The waiting, re-sending and starting shared by the lock-step simulator nodes.

    A subclass sets `gate`, `state_pub` and the flags below in its constructor, defines
    `_publish_state()` (which sets `last_publish`) and calls `_watch()` from a steady-clock timer.
    """

    gate: StartGate
    state_pub: CountedPublisher
    started: bool = False
    finished: bool = False
    state_held: bool = False  # a step made while paused: its state waits
    resends: int = 0  # re-sends of the current step's state (each a new stamp)
    started_at: float = 0.0
    last_publish: float = 0.0

    def _publish_state(self) -> None:
        raise NotImplementedError

    def _watch(self, wanted: int, resend_period: float, pending: Callable[[], str]) -> None:
        """Open the gate once `wanted` state subscribers and a commander are there; then re-send an
        unanswered state (`pending()` names the step it is for) after `resend_period` seconds."""
        if self.finished:
            return
        if not self.started:
            listening = self.state_pub.publisher.get_subscription_count()
            commanders = self.count_publishers(self.resolve_topic_name("command"))
            if listening >= wanted and commanders > 0:
                self.gate.open()  # starts once un-paused and matched
            else:
                self.get_logger().info(
                    f"waiting for {wanted} state subscribers (have {listening}) and a command publisher "
                    f"(have {commanders}); min_subscribers sets how many",
                    throttle_duration_sec=2.0,
                )
            return
        if not self.gate.open():
            self.last_publish = time.monotonic()  # paused: nothing is due for a re-send
            return
        if self.state_held:
            self.state_held = False
            self._publish_state()
            return
        if time.monotonic() - self.last_publish > resend_period:
            # a new stamp: to every listener this is a new state, answered once
            self.resends += 1
            self.get_logger().warning(f"no command for {pending()}: re-sending its state")
            self._publish_state()

    def _start(self) -> None:
        """The gate's on_start: the first state goes out."""
        self.started = True
        self.started_at = time.monotonic()
        self.get_logger().info(f"starting: {self.state_pub.publisher.get_subscription_count()} state subscribers, "
                               f"{self.count_publishers(self.resolve_topic_name('command'))} command publisher(s)")
        self._publish_state()
