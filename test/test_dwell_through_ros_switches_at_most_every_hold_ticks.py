"""Dwell through ROS: the queue demo (queue_sim, serve0, serve1, the mixer, the recorder as processes)
with hold_ticks 10, counted from mixer/selected by a listener in this process.

- The mixer switches at most once per 10 ticks; the only exception is a decision cut short because
  its controller missed its deadline (the mixer never waits on a dead controller), so every
  shorter run is matched by a cut reported in /diagnostics (`decisions_cut`).
- pi(serve0) enters |pi - 0.5| < 0.05 from 0.8 within 26,000 ticks (in-process, 30 seeds:
  4,000-13,000, bench/dwell_convergence.py).
- With no controller stale and no decision cut, the run is its in-process twin's
  (experiments/paper/dwell_run.py, seed 0) tick for tick, the same controllers and the same pi,
  so pi settles for good at the twin's tick (22,000; asserted: by 27,000).

Measured (2 loaded cores): 40,000 steps in 114 s, shortest run 10 ticks, settled at tick 22,000 as
the twin. Runs at load averages of 9-11 lost a controller answer now and then (one in about
10,000 states; with an hour's command_timeout the loop then waited for ever): the mixer resampled
after the deadline and the run left the twin (e.g. from tick 2,060), hence the two cases.
command_timeout here is 1.5 s, below queue_sim's 2 s re-send. The demo's recorder lost 0.3% of
the messages in one loaded run, so this process counts them itself.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest
from requirements import require

require("rclpy")
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Float64MultiArray, Int32  # noqa: E402

from improper_ros.experiments.demos.queue_demo import run_queue_demo  # noqa: E402
from improper_ros.experiments.paper.dwell_run import run_queue_with_dwell  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]

STEPS = 30_000
HOLD = 10
KEEP_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)


class Listener:
    def __init__(self, domain: int) -> None:
        self.selected: list[int] = []
        self.pi: list[float] = []
        self.reports: list[dict[str, str]] = []
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("dwell_listener", context=self.context)
        self.node.create_subscription(Int32, "/mixer/selected", lambda m: self.selected.append(m.data), KEEP_ALL)
        self.node.create_subscription(Float64MultiArray, "/mixer/probabilities",
                                      lambda m: self.pi.append(m.data[0]), KEEP_ALL)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        self.reports += [{kv.key: kv.value for kv in s.values} for s in msg.status if s.name == "improper_ros: mixer"]

    def drain(self, quiet: float = 1.0, timeout: float = 15.0) -> None:
        """Wait until nothing new has come for `quiet` s: what DDS still holds for us is taken first."""
        deadline, last, since = time.monotonic() + timeout, -1, time.monotonic()
        while time.monotonic() < deadline:
            count = len(self.selected) + len(self.pi)
            if count != last:
                last, since = count, time.monotonic()
            elif time.monotonic() - since >= quiet:
                return
            time.sleep(0.05)

    def close(self) -> None:
        self.executor.shutdown()
        self.thread.join(timeout=5)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def test_hold_ticks_10_through_ros(tmp_path: Path, ros_domain_id: int) -> None:
    listener = Listener(ros_domain_id)
    try:
        run_queue_demo(STEPS, tmp_path / "runs", ros_domain_id, timeout=1200,
                       mixer_parameters={"hold_ticks": str(HOLD), "command_timeout": "1.5"})
        listener.drain()  # the graph has stopped; take what was still on its way to us
    finally:
        listener.close()
    selected, pi, last = listener.selected, np.asarray(listener.pi), listener.reports[-1]
    assert len(selected) == len(pi) == STEPS
    runs = np.diff(np.r_[-1, np.flatnonzero(np.diff(selected) != 0)])
    cut = int(last["decisions_cut"])
    assert np.count_nonzero(runs < HOLD) <= cut, f"switches within {HOLD} ticks: {runs[runs < HOLD]}, cut {cut}"
    # the diagnostics count the same switches (the last report may precede the last ticks by < 1 s)
    switches = runs.size  # one run ends at each switch
    assert switches - 100 <= int(last["switches"]) <= switches <= STEPS // HOLD + cut
    assert any(float(r["switches_per_second"]) > 0 for r in listener.reports)
    assert abs(pi[0] - 0.8) < 0.01
    inside = np.flatnonzero(np.abs(pi - 0.5) < 0.05)
    assert inside.size and inside[0] <= 26_000, "pi(serve0) never entered the band"
    stale = int(last["stale_serve0"]) + int(last["stale_serve1"])
    if cut == 0 and stale == 0:
        twin = run_queue_with_dwell(0, HOLD, STEPS)
        assert selected == twin.selected.tolist(), "the ROS run forwarded another controller than its twin"
        np.testing.assert_allclose(pi, twin.drawn_from, atol=1e-9)
        outside = np.flatnonzero(np.abs(pi - 0.5) >= 0.05)
        assert outside[-1] + 1 <= 27_000, f"pi(serve0) left the band at tick {outside[-1]}"
