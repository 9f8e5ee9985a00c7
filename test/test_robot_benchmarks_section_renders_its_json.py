"""The robot section of BENCHMARKS.md renders bench/robot_mixture.py's JSON: every number from the file, the
learner's start beside its end, and the verdict on the issue's targets computed from it, not typed in."""

from __future__ import annotations

from improper_ros.experiments.generality.scoring import summarise
from improper_ros.experiments.robot.benchmarks_section import robot_lines
from improper_ros.experiments.robot.verdicts import robot_verdicts


def _judged(cte: float, departures: int = 0) -> dict:
    return {"value": -cte, "mean_abs_cte": cte, "max_abs_cte": 3 * cte, "departures": departures, "lap_time": 28.0}


def _course(learned: list[tuple[float, int]]) -> dict:
    """Three followers (0.10 with departures, 0.05, 0.06), best fixed (0.25, 0.75, 0) at 0.030; the learner's
    checkpoints (mean |cte|, departures) on both seeds."""
    alone = [_judged(0.10, 3), _judged(0.05), _judged(0.06)]
    fixed = [{"probabilities": p, "results": [judged] * 2}
             for p, judged in zip(([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]), alone, strict=True)]
    fixed += [{"probabilities": [0.25, 0.75, 0.0], "results": [_judged(0.030)] * 2},
              {"probabilities": [1 / 3] * 3, "results": [_judged(0.041)] * 2}]
    runs = {"robot": [{"steps": [0, 10_000, 20_000], "results": [_judged(c, d) for c, d in learned]}] * 2}
    summary = summarise(fixed, runs)
    follower = {"name": "short_lookahead", "method": "pure_pursuit", "speed": 1.5, "lookahead": 0.3}
    return {"labels": ["short_lookahead", "long_lookahead", "careful"], "rule": {"followers": [follower]},
            "judge": {"kind": "laps", "warmup_laps": 1, "laps": 2, "warmup_cap": 90.0, "window_cap": 180.0},
            "summary": summary, "verdicts": robot_verdicts(summary)}


def _data(learned: list[tuple[float, int]]) -> dict:
    return {"command": "bench/robot_mixture.py --seeds 2", "seeds": 2, "where": "this process", "seconds": 60.0,
            "learners": [{"label": "robot", "spec": "robot=config:config/robot_demo.yaml",
                          "settings": {"algorithm": "nac"}}],
            "courses": {"chicane": _course(learned)}}


def test_the_section_shows_every_policy_the_start_beside_the_end_and_the_verdict() -> None:
    text = "\n".join(robot_lines(_data([(0.041, 0), (0.031, 0), (0.032, 0)])))
    assert text.startswith("In process (the twin") and "2 seeds" in text and "### chicane" in text
    assert "short_lookahead (lookahead 0.3 m, 1.5 m/s)" in text and "then 2 laps" in text
    assert "| short_lookahead alone | 0.1000 | 0.300 | 3.0 | 28.0 |" in text
    assert "| best follower alone (out of sample) | 0.0500 |" in text
    assert "| best fixed, out of sample (0.25, 0.75, 0) | 0.0300 |" in text
    assert "| `robot` start | 0.0410 |" in text and "| `robot` end (20,000 ticks) | 0.0320 |" in text
    assert "end / best fixed 1.067 (start 1.367" in text and "end / best follower alone 0.640" in text
    assert "from tick 10,000 on" in text and "meets the issue's targets" in text


def test_a_miss_is_reported_as_one() -> None:
    drifted = "\n".join(robot_lines(_data([(0.041, 0), (0.031, 0), (0.059, 0)])))  # learning made it worse
    assert "end / best fixed 1.967 (start 1.367" in drifted and "never held to the end" in drifted
    assert "misses the issue's targets" in drifted
    assert "misses the issue's targets" in "\n".join(robot_lines(_data([(0.041, 0), (0.031, 0), (0.032, 1)])))
