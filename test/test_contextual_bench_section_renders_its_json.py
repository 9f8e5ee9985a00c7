"""BENCHMARKS.md's contextual section is rendered from bench/contextual.py's JSON, with the command that wrote
it and every verdict computed from the numbers; without the JSON it says so."""

from __future__ import annotations

import json
from pathlib import Path

from improper_ros.experiments.benchmarks import document
from improper_ros.experiments.benchmarks.registry import BENCHES

CONTEXTUAL = next(b for b in BENCHES if b.json == "build/contextual.json")


def _case(contextual: list[float], target: float, ratio: float | None = None) -> dict:
    return {"rates": [0.4, 0.4], "p_start": 0.8, "seeds": 2, "steps": 1000, "target": target,
            "target_lqf_ratio": ratio, "policy": {"policy_features": "bias_state", "policy_feature_scale": 5.0},
            "lqf": [1.5, 1.7], "stationary": [4.0, 6.0], "contextual": contextual, "best_stationary_p": 0.5,
            "grid_seeds": 2, "steps_to_target": [500, None]}


def test_the_section_says_what_was_met_and_what_was_not(tmp_path: Path) -> None:
    (tmp_path / "build").mkdir()
    missing = "\n".join(document.section(CONTEXTUAL, tmp_path))
    assert "Not measured: `build/contextual.json` is missing; `bench/contextual.py" in missing
    path = tmp_path / "build" / "contextual.json"
    path.write_text(json.dumps({
        "command": "bench/contextual.py --seeds 2",
        "equal_rates": _case([1.8, 2.0], 2.0), "unequal_rates": _case([3.0, 3.2], 2.08, 1.3),
        "path_graph": {"rates": [0.495] * 4, "controllers": ["max_weight", "mer"], "seeds": 2, "steps": 1000,
                       "policy": {"policy_features": "bias_state", "policy_feature_scale": 10.0,
                                  "theta_init": [0.0, 4.0]},
                       "mer": [30.0, 40.0], "max_weight": [35.0, 45.0], "contextual": [28.0, 36.0],
                       "paired_difference": [-2.0, -4.0]},
        "chain": {"seeds": 2, "steps": 1000, "policy": {"policy_features": "bias_state"}, "discount": 0.9,
                  "contextual": [0.41, 0.29], "mixture": 0.2993, "always_forward": 0.4305},
    }))
    section = "\n".join(document.section(CONTEXTUAL, tmp_path))
    assert section.startswith("## Contextual mixtures")
    assert "written by `bench/contextual.py --seeds 2`" in section
    assert "| contextual NAC | 1.90 | 1.80 | 2.00 |" in section
    assert "Target tail backlog <= 2: met" in section
    assert "1.3x LQF's median = 2.08: NOT met" in section
    assert "median 500 over the 1 of 2 seeds that held" in section
    assert "Contextual is below MER: -3.00 slots (-8.6%)" in section and "lower on 2 of 2 seeds" in section
    assert "above the (0.5, 0.5) mixture on 1 of 2 seeds" in section
