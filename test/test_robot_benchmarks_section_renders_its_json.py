"""The robot section of BENCHMARKS.md renders bench/robot_mixture.py's JSON: every number from the file,
and the verdict on the issue's targets computed from it, not typed in."""

from __future__ import annotations

from improper_ros.experiments.paper.robot_benchmarks import ROWS, robot_lines


def _data(learned_cte: float, learned_departures: float) -> dict:
    row = {"mean_abs_cte": 0.05, "max_abs_cte": 0.3, "departures": 0.0, "mean_lap_time": 28.1}
    summary = {name: dict(row) for name in ROWS}
    summary["best_fixed"]["mean_abs_cte"] = 0.0301
    summary["learned"].update(mean_abs_cte=learned_cte, departures=learned_departures)
    follower = {"name": "short_lookahead", "method": "pure_pursuit", "speed": 1.5, "lookahead": 0.4}
    return {"command": "bench/robot_mixture.py --seeds 5", "seeds": 5, "ticks": 4000, "eval_seconds": 30.0,
            "grid_step": 0.25, "courses": {"chicane": {
                "rule": {"followers": [follower]}, "summary": summary,
                "learned_over_best_base": learned_cte / 0.05, "learned_over_best_fixed": learned_cte / 0.0301}}}


def test_the_section_shows_the_files_numbers_and_its_verdict() -> None:
    text = "\n".join(robot_lines(_data(0.031, 0.0)))
    assert "`bench/robot_mixture.py --seeds 5`" in text and "5 seeds" in text and "4000 learning ticks" in text
    assert "### chicane" in text and "short_lookahead (lookahead 0.4 m, 1.5 m/s)" in text
    assert "| learned | 0.031 | 0.300 | 0.0 | 28.1 |" in text
    assert "learned / best base 0.620" in text and "learned / best fixed 1.030" in text
    assert "meets the issue's targets" in text


def test_a_miss_is_reported_as_one() -> None:
    assert "misses the issue's targets" in "\n".join(robot_lines(_data(0.04, 0.0)))  # 0.8 of the best base
    assert "misses the issue's targets" in "\n".join(robot_lines(_data(0.031, 1.0)))  # more departures
