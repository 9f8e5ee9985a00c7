"""Dwell through ROS: the queue demo (queue_sim, serve0, serve1, the mixer, the recorder as processes)
with hold_ticks 10. Counted from mixer/selected, the mixer switches at most once per 10 ticks, and
the run is its in-process twin's (experiments/paper/dwell_run.py, seed 0) tick for tick: the same
controller forwarded, the same pi, so pi(serve0) goes from 0.8 into |pi - 0.5| < 0.05 at the
twin's tick and stays there to the end.

The twin never declares a controller stale and never sees a re-sent state, so here neither may
happen: command_timeout and queue_sim's resend_period are an hour. With a command_timeout of 0.5 s
or 1.5 s, runs on two cores at load averages of 9-11 had controllers miss their deadline and the
sampling went another way. mixer/selected, mixer/probabilities and /diagnostics are counted by a
listener in this process (the demo's recorder, writing MCAP on the loaded cores, lost 0.3% of
them in one run).

Measured (2 loaded cores): 40,000 steps in 114 s; the shortest run between two switches 10 ticks;
pi settled for good at tick 22,000, the twin's. Asserted over 30,000 steps: the twin exactly, and
settled by 27,000.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")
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

    def close(self) -> None:
        self.executor.shutdown()
        self.thread.join(timeout=5)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def test_hold_ticks_10_through_ros(tmp_path: Path, ros_domain_id: int) -> None:
    listener = Listener(ros_domain_id)
    try:
        run_queue_demo(STEPS, tmp_path / "runs", ros_domain_id, timeout=1200,
                       mixer_parameters={"hold_ticks": str(HOLD), "command_timeout": "3600.0"},
                       sim_parameters={"resend_period": "3600.0"})
    finally:
        listener.close()
    selected, pi, reported = listener.selected, np.asarray(listener.pi), listener.reports
    assert len(selected) == len(pi) == STEPS
    switches = np.flatnonzero(np.diff(selected) != 0)
    assert np.diff(switches).min() >= HOLD and switches[0] + 1 >= HOLD, "a switch within hold_ticks ticks"
    # the diagnostics count the same switches (the last report may precede the last ticks by < 1 s)
    assert switches.size - 100 <= int(reported[-1]["switches"]) <= switches.size <= STEPS // HOLD
    assert any(float(r["switches_per_second"]) > 0 for r in reported)
    twin = run_queue_with_dwell(0, HOLD, STEPS)
    assert selected == twin.selected.tolist(), "the ROS run forwarded another controller than its twin"
    np.testing.assert_allclose(pi, twin.drawn_from, atol=1e-9)
    assert abs(pi[0] - 0.8) < 0.01
    outside = np.flatnonzero(np.abs(pi - 0.5) >= 0.05)
    assert outside[-1] + 1 <= 27_000, f"pi(serve0) left the band at tick {outside[-1]}"
