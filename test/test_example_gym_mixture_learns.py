"""examples/gym_mixture.py, run as a user runs it, at a short length (6000 steps, 5 evaluation episodes).

The example learns with the package's default learner (auto: blocks over episodes on this episodic
task). Measured with `python examples/gym_mixture.py --steps 6000 --episodes 5`: pi(angle) goes from
0.9 to 0.793, and the learned mixture's mean return is 173.8 against 45.0 for `angle` alone (40,000
steps: 0.378 and 424.2, above both policies, `spin` 209.6).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_the_example_moves_the_mixture_towards_the_better_one_and_plots_it(tmp_path: Path) -> None:
    plot = tmp_path / "probabilities.png"
    done = subprocess.run([sys.executable, str(REPO / "examples" / "gym_mixture.py"), "--steps", "6000",
                           "--episodes", "5", "--plot", str(plot)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg"})
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["steps"] == 6000 and summary["episodes"] > 0
    assert summary["learned_mixture"][0] < 0.9 - 0.053  # half the measured move of 0.107
    returns = summary["mean_return"]
    assert returns["learned"] > 2 * returns["angle"]  # measured 173.8 against 45.0
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
