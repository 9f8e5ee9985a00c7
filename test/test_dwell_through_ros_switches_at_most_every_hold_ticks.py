"""Dwell through ROS: the queue demo (queue_sim, serve0, serve1, the mixer, the recorder as processes)
with hold_ticks 10. Counted from the bag's mixer/selected, the mixer switches at most once per 10
ticks; pi(serve0) goes from 0.8 into |pi - 0.5| < 0.05 and stays there to the end.

Measured (one run, `make`-style venv, 2 loaded cores): 40,000 steps in 114 s, shortest run between
switches 10 ticks, pi settled for good at tick 22,000, the same tick as the in-process twin
(test_dwell_keeps_a_controller_and_still_converges.py, seed 0): lock-step pairing makes the ROS
run replay the in-process one. Asserted over 30,000 steps: settled by tick 27,000.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from improper_ros.bag.reader import read_messages
from improper_ros.experiments.demos.queue_demo import run_queue_demo

pytestmark = [pytest.mark.ros, pytest.mark.slow]

STEPS = 30_000
HOLD = 10


def test_hold_ticks_10_through_ros(tmp_path: Path, ros_domain_id: int) -> None:
    summary = run_queue_demo(STEPS, tmp_path / "runs", ros_domain_id, timeout=900,
                             mixer_parameters={"hold_ticks": str(HOLD)})
    selected, pi = [], []
    for message in read_messages(Path(summary["run_dir"]) / "bag", ["/mixer/selected", "/mixer/probabilities"]):
        if message.topic == "/mixer/selected":
            selected.append(message.message.data)
        else:
            pi.append(message.message.data[0])
    assert len(selected) == len(pi) == STEPS
    switches = np.flatnonzero(np.diff(selected) != 0)
    assert np.diff(switches).min() >= HOLD and switches[0] + 1 >= HOLD, "a switch within hold_ticks ticks"
    assert abs(pi[0] - 0.8) < 0.01
    outside = np.flatnonzero(np.abs(np.asarray(pi) - 0.5) >= 0.05)
    assert outside[-1] + 1 <= 27_000, f"pi(serve0) left the band at tick {outside[-1]}"
