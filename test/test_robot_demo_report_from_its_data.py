"""The robot demo's report pieces: the controller in use at each odometry message, the plots, and a report
whose numbers come from its summary."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from improper_ros.envs.courses import build_course
from improper_ros.experiments.demos.robot_demo import _controller_at, write_plots, write_report


def _data() -> dict:
    t = np.linspace(0.0, 10.0, 600)
    odom = np.column_stack([t, np.cos(t), np.sin(t), 100.0 + t / 5.0])  # wall time: 5 sim s per wall s
    selected = np.array([[100.0 + k / 100.0, k % 3] for k in range(200)])
    return {"odom": odom, "states": np.column_stack([0.01 * np.sin(t), np.zeros((600, 4))]), "departures": 0,
            "selected": selected, "probabilities": np.tile([0.2, 0.5, 0.3], (200, 1)),
            "controllers": ["short_lookahead", "long_lookahead", "careful"]}


def test_the_controller_in_use_is_the_last_one_forwarded_before_each_pose() -> None:
    selected = np.array([[1.0, 2], [2.0, 0], [3.0, 1]])
    assert _controller_at(np.array([0.5, 1.0, 1.5, 2.5, 9.0]), selected).tolist() == [-1, 2, 2, 0, 1]


def test_plots_and_report_are_written_from_the_summary(tmp_path: Path) -> None:
    plots = write_plots(tmp_path, _data(), build_course("chicane").points)
    assert plots == ["trajectory.png", "cross_track_error.png", "probabilities.png", "switch_rate.png"]
    assert all((tmp_path / p).stat().st_size > 5000 for p in plots)
    row = {"probabilities": [1.0, 0.0, 0.0], "mean_abs_cte": 0.0421, "max_abs_cte": 0.31, "departures": 2,
           "mean_lap_time": float("nan")}
    summary = {"course": "chicane", "command": "improper-ros demo robot", "sim_seconds": 120.0, "sim_per_wall": 5.21,
               "real_time_factor": 5.0, "seed": 0, "eval_seconds": 30.0, "grid_step": 0.5,
               "ros": {"mean_abs_cte": 0.05, "max_abs_cte": 0.4, "departures": 1, "switches_per_second": 12.5},
               "final_probabilities": {"short_lookahead": 0.2, "long_lookahead": 0.5, "careful": 0.3},
               "policies": {"short_lookahead": row}, "plots": plots}
    write_report(tmp_path, summary)
    text = (tmp_path / "report.md").read_text()
    assert "120.0 sim s at 5.21 sim s per wall s (asked: 5.0)" in text
    assert "| short_lookahead | 1.00, 0.00, 0.00 | 0.042 | 0.310 | 2 | – |" in text
    assert "![trajectory.png](trajectory.png)" in text and "12.50 switches per sim s" in text
