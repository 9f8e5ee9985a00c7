"""`improper-ros experiment queue` writes one JSON object per seed with the issue's keys, and a plot."""

from __future__ import annotations

import json
from pathlib import Path

from improper_ros.cli import main


def test_queue_experiment_json_and_plot(tmp_path: Path) -> None:
    out, plot = tmp_path / "runs.json", tmp_path / "p.png"
    code = main([
        "experiment", "queue", "--rates", "0.4", "0.3", "--controllers", "serve:0", "serve:1",
        "--algorithm", "nac", "--steps", "3000", "--seeds", "3", "--theta-init", "0.847", "0",
        "--json", str(out), "--plot", str(plot),
    ])
    assert code == 0
    result = json.loads(out.read_text())
    assert [run["seed"] for run in result["runs"]] == [0, 1, 2]
    for run in result["runs"]:
        assert run["steps"][0] == 0 and run["steps"][-1] == 3000
        assert all(b - a <= 100 for a, b in zip(run["steps"], run["steps"][1:], strict=False))
        assert len(run["probabilities"]) == len(run["steps"])
        assert abs(run["probabilities"][0][0] - 0.7) < 1e-3  # theta_init 0.847 = log(0.7/0.3)
        assert abs(sum(run["final_probabilities"]) - 1) < 1e-9
        assert run["mean_backlog"] > 0
        assert abs(run["best_fixed"][0] - 0.555) < 0.005
        assert run["steps_to_within_0.05"] is not None and run["steps_to_within_0.05"] <= 3000
    assert plot.stat().st_size > 0


def test_switch_reports_steps_after_the_switch(tmp_path: Path) -> None:
    out = tmp_path / "switch.json"
    main(["experiment", "queue", "--rates", "0.4", "0.3", "--steps", "8000", "--seeds", "2",
          "--switch-at", "4000", "--rates-after", "0.3", "0.4", "--json", str(out)])
    for run in json.loads(out.read_text())["runs"]:
        assert abs(run["best_fixed_after_switch"][0] - 0.445) < 0.005
        assert run["steps_to_within_0.05_after_switch"] is not None
