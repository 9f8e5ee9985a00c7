"""bench/robot_learning_ros.py's section renders its JSON: every run's numbers, the learned answer, and the
issue's verdicts computed from the file (learned <= 0.80 x the best follower alone and <= 1.15 x the best
fixed mixture, both measured through ROS, no more departures)."""

from __future__ import annotations

from pathlib import Path

import pytest
from registered_section import render_registered

from improper_ros.experiments.robot.learning_ros_section import verdicts


def _run(cte: float, departures: int = 0, twin: float | None = None) -> dict:
    run = {"mean_abs_cte": cte, "max_abs_cte": 3 * cte, "departures": departures, "odom_messages": 6000,
           "sim_seconds": 99.98, "moved_at": 1.2, "wall_seconds": 31.0}
    if twin is not None:
        run["twin"] = {"mean_abs_cte": twin, "max_abs_cte": 0.1, "departures": 0}
    return run


def _course(learned: float, learned_departures: int = 0) -> dict:
    result = {"config": "robot_demo.yaml", "runs": {
        "short_lookahead alone": _run(0.30, 12), "long_lookahead alone": _run(0.055), "careful alone": _run(0.059),
        "fixed (0.25, 0.0, 0.75)": _run(0.030, twin=0.025), "fixed (0.25, 0.75, 0.0)": _run(0.041, 1, twin=0.040)},
        "learned": {**_run(learned, learned_departures), "mixture": [0.25, 0.0, 0.75]}}
    return {**result, "verdicts": verdicts(result)}


def test_verdicts_pick_the_best_alone_and_fixed_by_departures_then_cte() -> None:
    v = _course(0.033)["verdicts"]
    assert v["best_alone"] == "long_lookahead alone" and v["best_fixed"] == "fixed (0.25, 0.0, 0.75)"
    assert v["over_best_alone"] == pytest.approx(0.033 / 0.055) and v["over_best_fixed"] == pytest.approx(1.1)
    assert v["meets"]
    assert not _course(0.036)["verdicts"]["meets"]  # 1.2 x the best fixed
    assert not _course(0.030, learned_departures=1)["verdicts"]["meets"]  # more departures than the best fixed


def test_the_section_shows_the_files_numbers_and_verdicts(tmp_path: Path) -> None:
    data = {"command": "bench/robot_learning_ros.py --json x.json", "warmup": 30.0, "window": 100.0,
            "learn_seconds": 1000.0, "real_time_factor": 5.0, "seed": 0,
            "courses": {"chicane": _course(0.033), "rounded_rectangle": _course(0.050)}}
    text = render_registered("build/robot_learning_ros.json", data, tmp_path)
    assert "written by `bench/robot_learning_ros.py --json x.json`" in text
    assert "the last 100 sim s of a 1000 s run" in text
    assert "| chicane | fixed (0.25, 0.0, 0.75) | 0.0300 | 0.0900 | 0 | 100.0 | 31 | 0.0250 | 0 | 1.20 |" in text
    assert "| chicane | careful alone | 0.0590 | 0.1770 | 0 | 100.0 | 31 | – | – | – |" in text
    # 0.030 / 0.025 = 1.20 is outside 15 %, 0.041 / 0.040 inside: on each of the two courses
    assert "Twin parity: 2 of 4 fixed policies within 15%." in text
    assert "| chicane | learning (robot_demo.yaml), answer (0.25, 0.00, 0.75) | 0.0330 |" in text
    assert "- chicane: learned / best follower alone (long_lookahead alone) 0.600, learned / best fixed " \
           "(fixed (0.25, 0.0, 0.75)) 1.100: meets the issue's targets." in text
    assert "- rounded_rectangle: learned / best follower alone (long_lookahead alone) 0.909" in text
    assert "misses the issue's targets" in text
