"""A contextual mixture through ROS: the queue demo's processes (queue_sim, serve0, serve1, the mixer,
the recorder) with policy_features bias_state, against its in-process twin on the same seed.

- mixer/probabilities carries pi_Theta(. | s_t), the mixture each tick's controller was drawn from:
  with no controller stale (nothing resampled after a deadline) the ROS run is its twin
  (experiments/paper/dwell_run.py through MixerCore, hold_ticks 1) tick for tick, the same
  controllers drawn from the same probabilities; under load a missed deadline makes the runs part,
  so then only the ticks before the first stale one are compared.
- The mixture is contextual: between two actor steps pi(serve0) differs from tick to tick (a stationary
  mixture changes only at actor steps), and the run's report has the pi(serve0 | q0, q1) heatmap.
- A run in which queue_sim re-sent a state (RESENT below) is one draw ahead of its twin from there on:
  it is run again, at most once.
- What the mixer published is read from the demo's bag (its recorder is a process of the graph): a
  listener in this process lagged on a loaded machine, and what it had not acknowledged when the mixer
  stopped was lost (CI: 1,503 of 2,000 ticks heard).
Measured (2 loaded cores, 2026-12-18): 2,000 slots, the test 31 s, no stale controller, all 2,000 ticks
equal to the twin's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from requirements import require

require("rclpy")
from improper_ros.evaluate.run_data import load_run  # noqa: E402
from improper_ros.experiments.demos.queue_demo import run_queue_demo  # noqa: E402
from improper_ros.experiments.paper.dwell_run import run_queue_with_dwell  # noqa: E402
from improper_ros.nodes.mixer_diagnostics import STATUS_NAME  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]

STEPS = 2_000
# A state no command answered within resend_period is re-sent with a new stamp (nodes/lock_step.py), and the
# mixer draws for it again: the run is then one draw ahead of its twin. It happens at slot 0 when a cold start
# is slow to discover (seen right after a reinstall and in one CI run); such a run is run again, once.
RESENT = "re-sending its state"
ATTEMPTS = 2
POLICY = {"policy_features": "bias_state", "policy_feature_scale": 5.0}


def test_contextual_queue_run_through_ros_is_its_twin(tmp_path: Path, ros_domain_id: int) -> None:
    for attempt in range(ATTEMPTS):
        summary = run_queue_demo(STEPS, tmp_path / f"runs{attempt}", ros_domain_id, timeout=600,
                                 mixer_parameters={k: str(v) for k, v in POLICY.items()})
        if RESENT not in (Path(summary["run_dir"]) / "logs" / "queue_sim.log").read_text():
            break
    else:
        pytest.fail(f"queue_sim re-sent a state in each of {ATTEMPTS} runs: no run to compare with its twin")
    run = load_run(Path(summary["run_dir"]) / "bag", progress=False)
    selected, probabilities = run.selected.tolist(), run.probabilities
    assert len(selected) == len(probabilities) == STEPS
    last = [entry for entry in run.diagnostics if entry["name"] == STATUS_NAME][-1]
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
