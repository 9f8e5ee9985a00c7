"""The sections of bench/robot_learner.py and bench/gradient_check.py render their JSON: every number from the file,
the start beside the end, and the verdict on the issue's targets computed from it, not typed in."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from improper_ros.experiments.benchmarks.sections import gradient_lines
from improper_ros.experiments.robot.learner_section import learner_lines

CHECKOUT = Path(__file__).resolve().parents[1]


def _learner_data(learned: float, learned_departures: float) -> dict:
    summary = {"start_mean_abs_cte": 0.041, "learned_mean_abs_cte": learned, "best_fixed_mean_abs_cte": 0.030,
               "best_follower_mean_abs_cte": 0.050, "learned_over_best_fixed": learned / 0.030,
               "learned_over_best_follower": learned / 0.050, "learned_departures": learned_departures,
               "best_fixed_departures": 0.0, "best_follower_departures": 0.0}
    seed = {"seed": 3, "learned_mixture": [0.25, 0.75, 0.0], "best_fixed_mixture": [0.3, 0.7, 0.0],
            "run_departures": 2}
    return {"command": "bench/robot_learner.py --seeds 2 --first-seed 3", "seeds": 2, "first_seed": 3,
            "ticks": 20_000, "grid_step": 0.1,
            "courses": {"chicane": {"settings": {"algorithm": "blocks"}, "summary": summary, "seeds": [seed]}}}


def test_the_learner_section_shows_the_start_beside_the_end_and_the_verdict() -> None:
    text = "\n".join(learner_lines(_learner_data(0.032, 0.0)))
    assert "seeds 3..4, 20,000 learning ticks" in text
    assert "| chicane | blocks | 0.0410 | 0.0320 | 0.0300 | 0.0500 | 1.067 | 0.640 | 0 / 0 / 0 | meets" in text
    assert "| chicane | 3 | (0.25, 0.75, 0.00) | (0.30, 0.70, 0.00) | 2 |" in text
    assert "misses the issue's targets" in "\n".join(learner_lines(_learner_data(0.034, 0.0)))  # 1.133 > 1.10
    assert "misses the issue's targets" in "\n".join(learner_lines(_learner_data(0.032, 1.0)))  # a departure more


def test_the_gradient_bench_writes_what_its_section_renders(tmp_path: Path) -> None:
    """The bench itself, the queues' check only (5,000 steps of each run, ~3 s): the section's numbers are the
    JSON's, and its verdict the recorded target's."""
    out = tmp_path / "gradient.json"
    done = subprocess.run([sys.executable, str(CHECKOUT / "bench" / "gradient_check.py"), "--courses", "--seeds",
                           "0,1", "--json", str(out)], capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    data = json.loads(out.read_text())
    [check] = data["checks"]
    assert check["task"] == "queues:0.4,0.4" and check["mixture"] == [0.8, 0.2] and check["target"] == {"above": 0.0}
    text = "\n".join(gradient_lines(data))
    assert "Seeds 0, 1." in text
    row = next(line for line in text.splitlines() if line.startswith("| queues:0.4,0.4"))
    assert f"| {check['cosine_of_means']:+.2f} | " in row and f"{check['update'][1]:+.4f} ± " in row
    assert row.endswith(f"| {'met' if check['cosine_of_means'] > 0 else 'NOT met'} (> 0) |")
    data["checks"][0]["cosine_of_means"] = -0.3
    assert "| -0.30 | NOT met (> 0) |" in "\n".join(gradient_lines(data))
