"""The report's pi(serve0 | q0, q1) map of a contextual two-queue run: each cell the mean probability the
ticks in that state were drawn with, over the second half; only for a run whose mixer reported a
contextual Theta (policy_dim > 1)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from improper_ros.evaluate.policy_map import first_controller_map, is_contextual_two_queue_run, plot_policy_map
from improper_ros.evaluate.run_data import RunData


def _run(policy_dim: str) -> RunData:
    # first half: states (0, 0) at pi 0.9 (not counted); second half: (2, 0) at 0.8 and 0.6, (0, 30) at 0.1
    states = [[0, 0]] * 4 + [[2, 0], [2, 0], [0, 30], [0, 30]]
    pi = [0.9] * 4 + [0.8, 0.6, 0.1, 0.1]
    return RunData(controllers=["serve0", "serve1"], probabilities=np.c_[pi, 1 - np.array(pi)],
                   state_names=["q0", "q1"], state_positions=np.array(states, dtype=float),
                   diagnostics=[{"policy_dim": "1"}, {"policy_dim": policy_dim}])


def test_cells_are_the_second_half_means_and_the_edge_holds_long_queues(tmp_path: Path) -> None:
    run = _run("3")
    assert is_contextual_two_queue_run(run)
    cells = first_controller_map(run)
    assert cells[2, 0] == 0.7 and cells[0, -1] == 0.1  # q1 = 30 falls in the last column
    assert np.isnan(cells[0, 0])  # visited in the first half only
    assert np.count_nonzero(~np.isnan(cells)) == 2
    assert plot_policy_map(run, tmp_path / "policy_map.png").stat().st_size > 0


def test_a_stationary_run_gets_no_map() -> None:
    assert not is_contextual_two_queue_run(_run("1"))
    assert not is_contextual_two_queue_run(RunData(state_names=["q0", "q1"]))
