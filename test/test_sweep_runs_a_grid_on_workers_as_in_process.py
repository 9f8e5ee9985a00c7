"""`improper-ros sweep`: a user's grid (settings x seeds x cases) runs on worker processes with the
result of an in-process run, in grid order, and a grid that cannot run stops with exit 2 and one line
naming what is wrong, before any trial runs.

Measured (2 cores, shared): the 2-cell x 2-seed grid of 3,000 steps takes about 10 s on 2 workers.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from improper_ros.experiments.paper.sweep import Sweep, SweepError, run_sweep

GRID = {"cases": ["nac_equal_rates"], "algorithms": ["nac"], "steps": 3000, "seeds": [0, 1],
        "settings": {"actor_step_size": [0.05, 0.2]}}


def test_a_grid_on_two_workers_is_the_grid_in_process() -> None:
    here = run_sweep(GRID, workers=0, progress=False)
    there = run_sweep(GRID, workers=2, progress=False)
    assert here["cells"] == there["cells"]
    assert [c["settings"]["actor_step_size"] for c in here["cells"]] == [0.05, 0.2]  # grid order
    # the settings reach the learner: same seeds, another actor step, other trajectories
    assert here["cells"][0]["final_probabilities"] != here["cells"][1]["final_probabilities"]


@pytest.mark.parametrize(("grid", "named"), [
    ({**GRID, "sede": 3}, "sede"),
    ({**GRID, "cases": ["nac_nowhere"]}, "nac_nowhere"),
    ({**GRID, "algorithms": ["ppo"]}, "ppo"),
    ({**GRID, "seeds": 0}, "seeds"),
    ({**GRID, "settings": {"actor_step_size": [-1.0]}}, "actor_step_size"),
])
def test_a_bad_grid_is_refused_naming_the_key(grid: dict, named: str) -> None:
    with pytest.raises(SweepError, match=named):
        run_sweep(grid, workers=0, progress=False)


def test_the_command_prints_a_table_and_exits_2_on_a_bad_grid(tmp_path: Path) -> None:
    good, bad = tmp_path / "good.yaml", tmp_path / "bad.yaml"
    good.write_text("cases: [nac_equal_rates]\nsteps: 2000\nseeds: 1\nsettings: {actor_step_size: [0.1]}\n")
    bad.write_text("cases: [nac_equal_rates]\nsettings: {actor_step_size: 0.1}\n")
    command = [sys.executable, "-m", "improper_ros.cli", "sweep", "--quiet", "--workers", "0"]
    done = subprocess.run([*command, str(good), "--json", str(tmp_path / "cells.json")], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "| nac_equal_rates | nac | actor_step_size=0.1 |" in done.stdout and (tmp_path / "cells.json").exists()
    refused = subprocess.run([*command, str(bad)], capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2
    ours = [line for line in refused.stderr.splitlines() if line.startswith("improper-ros sweep:")]
    assert len(ours) == 1 and "settings" in ours[0] and "Traceback" not in refused.stderr


def test_sweep_from_python_takes_the_typed_grid() -> None:
    sweep = Sweep(cases=("nac_equal_rates",), steps=1000, seeds=(3,))
    result = run_sweep(sweep, workers=0, progress=False)
    assert result["cells"][0]["seeds"] == [3] and result["engine"]["trials"] == 1
