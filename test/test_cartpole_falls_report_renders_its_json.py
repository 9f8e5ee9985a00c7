"""The paper report's cartpole falls section: both operating points, the paper's values and the
delta rule's search, every number taken from the table's JSON."""

from __future__ import annotations

from improper_ros.experiments.paper.cartpole_table import PAPER_TABLE_VALUES
from improper_ros.experiments.paper.report import falls_lines


def _experiment(perturbation: str, scale: float, seed: int, falls: int, mean: float, rollout: int) -> dict:
    rows = {name: {"mean_steps": mean + i, "falls": falls + i} for i, name in enumerate(("K1", "K2", "K_opt"))}
    rows["learned"] = {"mean_steps": 499.5, "falls": 3, "probabilities": [0.37, 0.63]}
    return {
        "rows": {name: rows[name] for name in ("K1", "K2", "learned", "K_opt")},
        "setup": {"perturbation": perturbation, "perturbation_scale": scale, "perturbation_seed": seed,
                  "paper_delta_std": 0.1, "trials": 77, "max_steps": 433, "initial_probability_K1": 0.9},
        "learning": {"algorithm": "spge", "steps": 12345, "episodes": 67, "spge_rollout_length": rollout},
    }


def test_both_points_paper_values_and_search_come_from_the_data() -> None:
    table = _experiment("absolute", 3.0, 123, 31, 411.25, 432)
    table["harsh"] = _experiment("relative", 0.7, 11, 97, 201.75, 200)
    table["paper_values"] = PAPER_TABLE_VALUES
    table["delta_search"] = {
        "pick": {"perturbation": "absolute", "scale": 3.0, "seed": 123},
        "falls": {"K1": 31, "K2": 44, "K1_mean_steps": 481.5, "K2_mean_steps": 470.25},
        "rungs": [{"std": 0.1, "seeds_tried": 250, "k1_in_band": 0, "pick": None},
                  {"std": 3.0, "seeds_tried": 124, "k1_in_band": 9, "pick": 123}],
        "rule": {"std_ladder": [0.1, 3.0], "seeds_per_std": 250, "falls_band": [25, 55], "trials": 100},
    }
    text = "\n".join(falls_lines(table))
    print(text)
    assert "Delta absolute, scale 3, seed 123 (entries' std 30x the paper's 0.1)" in text
    assert "77 trials of at most 433 steps" in text and "12345 steps (67 episodes)" in text
    assert "(lt 432; deviation: SPGEConfig.fast() has lt 200)" in text
    assert "| K1 = K_opt + Delta | 411.2 | 31 of 77 |" in text  # 411.25 rounds to even
    assert "| learned (0.37, 0.63) | 499.5 | 3 of 77 |" in text
    assert "Delta relative, scale 0.7, seed 11;" in text and "| K2 = K_opt - Delta | 202.8 | 98 of 77 |" in text
    assert "(lt 200)" in text
    # the paper's own numbers only in their labelled table
    assert "**The paper's values**" in text
    assert "| K_conv (0.53, 0.47) | 465 | 8 |" in text and "| K1 = K_opt + Delta | 403 | 38 |" in text
    assert "| 0.1 | 250 | 0 | - |" in text and "| 3 | 124 | 9 | 123 |" in text
    assert "seed in 0..249" in text
    assert "Pick: std 3, seed 123: K1 falls 31, K2 44 times (mean steps 481.5, 470.2)." in text


def test_a_summary_from_before_the_paper_point_still_renders() -> None:
    table = _experiment("relative", 0.7, 11, 100, 207.4, 200)
    del table["setup"]["perturbation"], table["setup"]["paper_delta_std"], table["learning"]["spge_rollout_length"]
    text = "\n".join(falls_lines(table))
    assert "Delta relative, scale 0.7, seed 11;" in text and "lt " not in text
    assert "paper's values" not in text
