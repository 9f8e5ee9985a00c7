"""The robot demo's report pieces: the controller in use at each odometry message, the plots (the
probabilities plot without its start-up spike), and a report whose numbers come from its summary."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import improper_ros.experiments.demos.robot_demo as robot_demo
from improper_ros.envs.courses import build_course
from improper_ros.experiments.demos.robot_demo import _controller_at, write_plots, write_report


def _data() -> dict:
    t = np.linspace(0.0, 10.0, 600)
    odom = np.column_stack([t, np.cos(t), np.sin(t), 100.0 + t / 5.0])  # wall time: 5 sim s per wall s
    selected = np.array([[100.0 + k / 100.0, k % 3] for k in range(200)])
    # as a run's first ticks are: only `careful` was fresh, so the sampling probabilities put 1 on it
    sampled = np.tile([0.2, 0.5, 0.3], (200, 1))
    sampled[:3] = [0.0, 0.0, 1.0]
    return {"odom": odom, "states": np.column_stack([0.01 * np.sin(t), np.zeros((600, 4))]), "departures": 0,
            "selected": selected, "probabilities": sampled, "learned": np.tile([1 / 3, 1 / 3, 1 / 3], (200, 1)),
            "controllers": ["short_lookahead", "long_lookahead", "careful"]}


RECORDING = {"topics": {"/odom": {"recorded": 601, "by_sequence": 601, "by_simulator": 601, "lost": 0}},
             "simulator": None, "lost": 0, "complete": True, "rule": "the rule"}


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
               "recording": RECORDING, "policies": {"short_lookahead": row}, "plots": plots}
    summary = robot_demo.strict(summary)
    write_report(tmp_path, summary)
    text = (tmp_path / "report.md").read_text()
    assert "120.0 sim s at 5.21 sim s per wall s (asked: 5.0)" in text
    # the lap time never measured is NaN in the twin's row, null in the summary, a dash in the report
    assert summary["policies"]["short_lookahead"]["mean_lap_time"] is None
    assert "| short_lookahead | 1.00, 0.00, 0.00 | 0.042 | 0.310 | 2 | – |" in text
    assert "![trajectory.png](trajectory.png)" in text and "12.50 switches per sim s" in text
    assert "Recording: nothing lost (601 messages on 1 checked topics" in text


def test_the_probabilities_plot_is_the_learned_mixture_without_the_start_spike(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The sampling probabilities of the first ticks put 1.0 on the one follower fresh then (the
    spike at tick 0); the plot shows softmax(theta_t) of mixer/learning, which starts uniform."""
    drawn: dict[str, list[np.ndarray]] = {}
    save = robot_demo._save

    def keep_lines(figure, path: Path) -> str:
        drawn[path.name] = [np.asarray(line.get_ydata()) for line in figure.axes[0].lines]
        return save(figure, path)

    monkeypatch.setattr(robot_demo, "_save", keep_lines)
    data = _data()
    assert data["probabilities"][0].max() == 1.0  # the spike is in the data
    write_plots(tmp_path, data, build_course("chicane").points)
    lines = drawn["probabilities.png"]
    assert len(lines) == 3
    assert all(line[0] == pytest.approx(1 / 3) for line in lines)
    assert max(line.max() for line in lines) < 0.5


def test_a_robot_summary_with_nan_is_written_as_strict_json(tmp_path: Path) -> None:
    from improper_ros.evaluate.strict_json import write_json

    summary = {"policies": {"careful": {"mean_lap_time": float("nan"), "max": np.float64("inf")}},
               "counts": np.array([1, 2]), "ok": np.bool_(True)}
    write_json(tmp_path / "summary.json", summary)

    def refuse(name: str) -> None:
        raise ValueError(f"{name} in summary.json")

    parsed = json.loads((tmp_path / "summary.json").read_text(), parse_constant=refuse)
    assert parsed == {"policies": {"careful": {"mean_lap_time": None, "max": None}}, "counts": [1, 2], "ok": True}
