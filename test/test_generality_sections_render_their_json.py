"""BENCHMARKS.md's Generality and PPO sections render bench/generality.py's JSON: every number from the file, the
verdicts computed from it (a learner that ends below its start, or below 0.95, is reported as missing)."""

from __future__ import annotations

from improper_ros.experiments.generality.benchmarks_section import generality_lines, ppo_lines
from improper_ros.experiments.generality.scoring import summarise


def _results(values: list[float]) -> list[dict]:
    return [{"value": v} for v in values]


def _task(kind: str, learner_end: float, ppo_curve: list[float]) -> dict:
    fixed = [{"probabilities": [1.0, 0.0], "results": _results([-10, -10])},
             {"probabilities": [0.0, 1.0], "results": _results([-20, -20])},
             {"probabilities": [0.5, 0.5], "results": _results([-2, -2])}]
    steps = [0, 500, 1000]
    runs = {"default": [{"steps": steps, "results": _results([-20, -2, learner_end])}] * 2,
            "PPO": [{"steps": steps, "results": _results(ppo_curve)}] * 2}
    return {"title": kind, "kind": kind, "budget": 1000, "labels": ["a", "b"], "start": [0.8, 0.2],
            "summary": summarise(fixed, runs)}


def _data() -> dict:
    return {"command": "bench/generality.py --seeds 2 --ppo", "seeds": 2, "scale": 1.0, "where": "this process",
            "seconds": 120.0, "ppo": True,
            "learners": [{"label": "default", "spec": "default", "settings": {}}],
            "tasks": {"two_queue": _task("queue", -2.0, [-20, -20, 1.0]), "acrobot": _task("gym", -11.0, [-20] * 3)}}


def test_the_generality_section_shows_the_files_numbers_and_verdicts() -> None:
    text = "\n".join(generality_lines(_data()))
    assert text.startswith("2 seeds, on ")
    assert "| two_queue | a, b | -20.000 (b) | -10.000 | -2.000 | -2.000 (0.5, 0.5) | -2.000 | (0.8, 0.2) |" in text
    assert "| two_queue | 1,000 | 0.00 -> **1.00** (500) |" in text
    assert "| acrobot | 1,000 | 0.00 -> **0.50** (not within 1,000) |" in text
    assert "`default`: NOT met on 1 of 2: acrobot." in text


def test_the_ppo_section_compares_steps_and_says_where_ppo_ends_above_the_best_fixed() -> None:
    text = "\n".join(ppo_lines(_data()))
    assert "| two_queue | 1,000 | 500 | 1.00 | 1,000 | 1.17 |" in text  # PPO: (1 + 20) / 18
    assert "- two_queue, `default`: 500 against PPO's 1,000: NOT met." in text  # 500 * 5 > 1,000
    assert "acrobot, `default`" not in text  # the comparison is asked on the queues and the robot only
    assert "it does on: two_queue (1.17)." in text
