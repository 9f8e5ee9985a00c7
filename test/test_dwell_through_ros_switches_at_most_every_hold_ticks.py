"""Dwell through ROS: the queue demo (queue_sim, serve0, serve1, the mixer, the recorder as processes)
with hold_ticks 10, counted from mixer/selected and mixer/probabilities in the demo's bag (the
recorder drains before any node stops, and the summary's `recording` proves the bag whole by the
writers' sequence numbers); the mixer's /diagnostics come to a listener in this process.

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
command_timeout here is 1.5 s, below queue_sim's 2 s re-send. A listener in this process once
counted the ticks itself; in a CI run it lagged the mixer by 1,619 messages when the demo stopped
the graph (the recorder had drained, this process had not), and the tail was gone with the mixer.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from requirements import require

require("rclpy")
from dds_observer import ObserverNode, mixer_statuses  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from strict_json_file import assert_nothing_lost, read_strict_json  # noqa: E402

from improper_ros.bag.reader import read_messages  # noqa: E402
from improper_ros.experiments.demos.queue_demo import run_queue_demo  # noqa: E402
from improper_ros.experiments.paper.dwell_run import run_queue_with_dwell  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]

STEPS = 30_000
HOLD = 10


class Listener(ObserverNode):
    def __init__(self, domain: int) -> None:
        super().__init__("dwell_listener", domain)
        self.reports: list[dict[str, str]] = []
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self.spin()

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        self.reports += mixer_statuses(msg)


def test_hold_ticks_10_through_ros(tmp_path: Path, ros_domain_id: int) -> None:
    listener = Listener(ros_domain_id)
    try:
        summary = run_queue_demo(STEPS, tmp_path / "runs", ros_domain_id, timeout=1200,
                                 mixer_parameters={"hold_ticks": str(HOLD), "command_timeout": "1.5"})
    finally:
        listener.close()
    run = Path(summary["run_dir"])
    assert_nothing_lost(read_strict_json(run / "summary.json")["recording"], ("/state", "/reward"))
    selected: list[int] = []
    pi_list: list[float] = []
    for message in read_messages(run / "bag", ["/mixer/selected", "/mixer/probabilities"]):
        if message.topic == "/mixer/selected":
            selected.append(int(message.message.data))
        else:
            pi_list.append(float(message.message.data[0]))
    pi, last = np.asarray(pi_list), listener.reports[-1]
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
