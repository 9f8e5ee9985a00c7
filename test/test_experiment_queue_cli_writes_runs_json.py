"""`improper-ros experiment queue` writes one JSON object per seed with the issue's keys, and a plot.

The values are checked where a wrong learner or a wrong metric would show: from pi(serve 0) = 0.2
(0.355 from p*) each seed enters and holds the band of the analytic p* = 0.555, ends within 0.05 of
it, and drains the queues to about the best fixed mixture's exact mean backlog. Measured (this
code, `--steps 6000 --seeds 3`): steps to the band 1,800 / 1,500 / 1,300 (bound 3,600, 2x the
largest); final pi(serve 0) 0.557 / 0.566 / 0.559; mean backlog 2.79 over the seeds against the
exact 3.00 (-7 %; bound 15 %). After a switch from (0.25, 0.5) to (0.5, 0.25) (p* 0.366 -> 0.634):
3,700 and 6,500 steps (bound 13,000) and final 0.653 / 0.669.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from improper_ros.cli import main
from improper_ros.experiments.paper.queue_experiment import exact_two_queue_backlog


def test_queue_experiment_json_and_plot(tmp_path: Path) -> None:
    out, plot = tmp_path / "runs.json", tmp_path / "p.png"
    code = main([
        "experiment", "queue", "--rates", "0.4", "0.3", "--controllers", "serve:0", "serve:1",
        "--algorithm", "nac", "--steps", "6000", "--seeds", "3", "--theta-init", str(math.log(0.25)), "0",
        "--json", str(out), "--plot", str(plot),
    ])
    assert code == 0
    result = json.loads(out.read_text())
    assert [run["seed"] for run in result["runs"]] == [0, 1, 2]
    for run in result["runs"]:
        assert run["steps"][0] == 0 and run["steps"][-1] == 6000
        assert all(b - a <= 100 for a, b in zip(run["steps"], run["steps"][1:], strict=False))
        assert len(run["probabilities"]) == len(run["steps"])
        assert abs(run["probabilities"][0][0] - 0.2) < 1e-9  # theta_init log(1/4) = log(0.2/0.8)
        assert abs(sum(run["final_probabilities"]) - 1) < 1e-9
        assert abs(run["best_fixed"][0] - 0.555) < 0.001
        assert run["steps_to_band"] is not None and 0 < run["steps_to_band"] <= 3_600
        assert abs(run["final_probabilities"][0] - run["best_fixed"][0]) < 0.05
    backlog = np.mean([run["mean_backlog"] for run in result["runs"]])
    exact = exact_two_queue_backlog((0.4, 0.3), result["runs"][0]["best_fixed"][0])
    assert abs(backlog / exact - 1) <= 0.15, (backlog, exact)
    assert plot.stat().st_size > 0


def test_switch_reports_steps_after_the_switch(tmp_path: Path) -> None:
    out = tmp_path / "switch.json"
    main(["experiment", "queue", "--rates", "0.25", "0.5", "--steps", "12000", "--seeds", "2",
          "--switch-at", "4000", "--rates-after", "0.5", "0.25", "--theta-init", str(math.log(0.366 / 0.634)), "0",
          "--json", str(out)])
    for run in json.loads(out.read_text())["runs"]:
        assert abs(run["best_fixed_after_switch"][0] - 0.634) < 0.001
        assert run["steps_to_band_after_switch"] is not None and 0 < run["steps_to_band_after_switch"] <= 13_000
        assert abs(run["final_probabilities"][0] - 0.634) < 0.05
