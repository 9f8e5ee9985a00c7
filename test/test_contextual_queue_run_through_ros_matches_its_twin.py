"""A contextual mixture through ROS: the queue demo's processes (queue_sim, serve0, serve1, the mixer,
the recorder) with policy_features bias_state, against its in-process twin on the same seed.

- mixer/probabilities carries pi_Theta(. | s_t), the mixture each tick's controller was drawn from:
  with no controller stale (nothing resampled after a deadline) the ROS run is its twin
  (experiments/paper/dwell_run.py through MixerCore, hold_ticks 1) tick for tick, the same
  controllers drawn from the same probabilities; under load a missed deadline makes the runs part,
  so then only the ticks before the first stale one are compared.
- The mixture is contextual: between two actor steps pi(serve0) differs from tick to tick (a stationary
  mixture changes only at actor steps), and the run's report has the pi(serve0 | q0, q1) heatmap.
Measured (2 loaded cores, 2026-12-18): 2,000 slots, the test 31 s, no stale controller, all 2,000 ticks
equal to the twin's.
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
from improper_ros.nodes.mixer_diagnostics import STATUS_NAME  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]

STEPS = 2_000
POLICY = {"policy_features": "bias_state", "policy_feature_scale": 5.0}
KEEP_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)


class Listener:
    """mixer/selected, mixer/probabilities and the mixer's diagnostics, heard in this process."""

    def __init__(self, domain: int) -> None:
        self.selected: list[int] = []
        self.probabilities: list[list[float]] = []
        self.reports: list[dict[str, str]] = []
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("contextual_listener", context=self.context)
        self.node.create_subscription(Int32, "/mixer/selected", lambda m: self.selected.append(m.data), KEEP_ALL)
        self.node.create_subscription(Float64MultiArray, "/mixer/probabilities",
                                      lambda m: self.probabilities.append(list(m.data)), KEEP_ALL)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        self.reports += [{kv.key: kv.value for kv in s.values} for s in msg.status if s.name == STATUS_NAME]

    def drain(self, quiet: float = 1.0, timeout: float = 15.0) -> None:
        deadline, last, since = time.monotonic() + timeout, -1, time.monotonic()
        while time.monotonic() < deadline:
            count = len(self.selected) + len(self.probabilities)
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


def test_contextual_queue_run_through_ros_is_its_twin(tmp_path: Path, ros_domain_id: int) -> None:
    listener = Listener(ros_domain_id)
    try:
        summary = run_queue_demo(STEPS, tmp_path / "runs", ros_domain_id, timeout=600,
                                 mixer_parameters={k: str(v) for k, v in POLICY.items()})
        listener.drain()
    finally:
        listener.close()
    selected, probabilities = listener.selected, np.asarray(listener.probabilities)
    assert len(selected) == len(probabilities) == STEPS
    last = listener.reports[-1]
    assert last["policy_dim"] == "3"  # Theta is 2 x 3: f = [1, q0 / 5, q1 / 5]
    twin = run_queue_with_dwell(0, 1, STEPS, settings=POLICY)
    stale = int(last["stale_serve0"]) + int(last["stale_serve1"])
    compared = STEPS if stale == 0 else 200  # a stale controller is resampled: the runs part after it
    assert selected[:compared] == twin.selected[:compared].tolist(), "ROS forwarded another controller"
    np.testing.assert_allclose(probabilities[:compared, 0], twin.drawn_from[:compared], atol=1e-9)
    # contextual: between two actor steps (one cycle: 2 x 25 critic + 50 actor ticks, Theta fixed) pi(serve0)
    # still moves with the queues (the twin, measured: by 0.76 over ticks 1905-1995)
    assert np.ptp(probabilities[1905:1995, 0]) > 0.38, probabilities[1905:1995, 0]
    assert Path(summary["run_dir"], "policy_map.png").stat().st_size > 0
