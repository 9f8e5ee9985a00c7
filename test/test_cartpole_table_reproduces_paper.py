"""The paper's cartpole table at its operating point, the harsh Delta's table, the corner, the CLI.

Measured (`improper-ros experiment cartpole --table --trials 100 --json`, seed 0, pybullet):
paper point (absolute Delta, std 5.0, seed 446): K1 487.0 mean steps upright, 26 falls of 100;
K2 475.8, 40; learned (0.61, 0.39) from pi(K1) = 0.9, 500.0, 0; K_opt 500.0, 0. The paper:
K1 403, 38; K2 355, 46; K_conv 465, 8; K_opt 0 falls. Harsh point (`--delta harsh`): K1 207.4, 100;
K2 190.1, 100; learned (0.58, 0.42) 500.0, 0; K_opt 500.0, 0. Each table takes ~10-15 s here.
"""

from __future__ import annotations

import argparse
import json

import pytest

from improper_ros.experiments.cli import cartpole as cartpole_cli
from improper_ros.experiments.paper.cartpole_operating_points import HARSH_DELTA, PAPER_DELTA
from improper_ros.experiments.paper.cartpole_table import CartpoleExperimentConfig, run_corner, run_table

ROWS = ("K1", "K2", "learned", "K_opt")


@pytest.mark.slow
def test_paper_point_table_meets_the_must_show_targets() -> None:
    """K1's and K2's falls are not asserted here: the rule in delta_rule.py picked the seed for them
    falling within FALLS_BAND (test_cartpole_delta_rule_picks_the_cached_seed checks that pick).
    Asserted is what the rule does not choose: the learned mixture's falls, K_opt's, and that the
    mixture beats both base controllers it was learned from. Measured: learned 0 falls, 500.0 mean
    steps, pi(K1) 0.614; K_opt 0 falls (seeded: the same numbers every run)."""
    result = run_table(CartpoleExperimentConfig(trials=100), progress=False)
    print({row: result[row] for row in ROWS})
    assert result["setup"]["operating_point"] == "paper"
    assert result["setup"]["perturbation"] == "absolute"
    assert result["learned"]["falls"] == 0  # measured 0 (the paper's K_conv: 8)
    assert result["learned"]["mean_steps"] == 500.0  # measured 500.0: every trial upright to the cap
    assert result["learned"]["falls"] < min(result["K1"]["falls"], result["K2"]["falls"])
    assert result["K_opt"]["falls"] == 0 and result["K_opt"]["mean_steps"] == 500.0
    # learning moved away from pi(K1) = 0.9 (where 1 of 100 falls: the falls bound alone cannot tell)
    assert 0.45 <= result["learned"]["probabilities"][0] <= 0.75  # measured 0.614
    assert result["setup"]["spectral_radius"]["K1"] > 1.0  # measured 1.008: unstable, slowly
    assert result["setup"]["spectral_radius"]["K2"] > 1.0  # measured 1.006
    assert result["learning"]["spge_rollout_length"] == 499


@pytest.mark.slow
def test_harsh_point_table_keeps_its_own_results() -> None:
    result = run_table(CartpoleExperimentConfig.at("harsh", trials=100), progress=False)
    print({row: result[row] for row in ROWS})
    assert result["setup"]["operating_point"] == "harsh"
    assert result["K1"]["falls"] == 100 and result["K2"]["falls"] == 100  # measured 100, 100
    assert result["K1"]["mean_steps"] <= 400.0  # measured 207.4
    assert result["learned"]["falls"] <= 2  # measured 0
    assert 0.1 < result["learned"]["probabilities"][0] < 0.8  # measured 0.58
    assert result["K_opt"]["falls"] == 0


@pytest.mark.slow
def test_corner_scenario_ends_on_k_opt() -> None:
    """Paper point, 500,000 steps from pi(K_opt) = 0.2: measured pi(K_opt) 0.991 (seed 0; seeds 1-3:
    0.947, 0.914, 0.946); 150,000 steps reach only ~0.45."""
    result = run_corner(CartpoleExperimentConfig(), progress=False)
    print(result["probabilities"])
    assert result["operating_point"] == "paper"
    assert result["probabilities"][0] >= 0.9
    assert result["success"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="improper-ros experiment")
    cartpole_cli.register(parser.add_subparsers(dest="name", required=True))
    return parser


def test_cli_prints_the_documented_json_on_stdout(capsys) -> None:
    args = _parser().parse_args(
        ["cartpole", "--table", "--trials", "2", "--max-steps", "20", "--learning-steps", "300", "--json", "--quiet"]
    )
    assert args.func(args) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out)  # stdout is the JSON alone; the text table went to stderr
    assert "K_opt + Delta" in captured.err
    for row in ROWS:
        assert set(result[row]) >= {"mean_steps", "falls"}
        assert 0 <= result[row]["falls"] <= 2
        assert 0.0 < result[row]["mean_steps"] <= 20.0
    assert len(result["learned"]["probabilities"]) == 2
    assert result["learning"] == {"algorithm": "spge", "episodes": result["learning"]["episodes"],
                                  "steps": 300, "spge_rollout_length": 499}
    assert result["setup"]["operating_point"] == "paper"
    assert (result["setup"]["perturbation"], result["setup"]["perturbation_scale"],
            result["setup"]["perturbation_seed"]) == (PAPER_DELTA.perturbation, PAPER_DELTA.scale, PAPER_DELTA.seed)
    assert result["paper_values"]["K1"] == {"mean_steps": 403, "falls": 38}


def test_cli_harsh_flag_selects_the_relative_delta(tmp_path) -> None:
    out = tmp_path / "table.json"
    args = _parser().parse_args(["cartpole", "--delta", "harsh", "--trials", "1", "--max-steps", "10",
                                 "--learning-steps", "50", "--json", str(out), "--quiet"])
    assert args.func(args) == 0
    setup = json.loads(out.read_text())["setup"]
    assert setup["operating_point"] == "harsh"
    assert (setup["perturbation"], setup["perturbation_scale"], setup["perturbation_seed"]) == (
        HARSH_DELTA.perturbation, HARSH_DELTA.scale, HARSH_DELTA.seed)


def test_cli_rejects_bad_settings(capsys) -> None:
    args = _parser().parse_args(["cartpole", "--trials", "0", "--quiet"])
    assert args.func(args) == 2
    assert "trials" in capsys.readouterr().err
    args = _parser().parse_args(["cartpole", "--perturbation-scale", "-1", "--quiet"])
    assert args.func(args) == 2
    assert "perturbation_scale" in capsys.readouterr().err


def test_cli_search_delta_uses_the_rules_pick_and_reports_the_search(tmp_path, monkeypatch) -> None:
    """Wiring only (the rule itself: test_cartpole_delta_rule_picks_the_cached_seed): a stand-in rule
    whose pick differs from the cached one must be the table's Delta, and its search the JSON's."""
    from improper_ros.experiments.paper import delta_rule
    from improper_ros.experiments.paper.cartpole_operating_points import Delta

    def stand_in(env, progress=False):
        return delta_rule.DeltaSearch(Delta("absolute", 2.0, 7), {"K1": 30, "K2": 31, "K1_mean_steps": 490.0,
                                                                  "K2_mean_steps": 489.0},
                                      [{"std": 2.0, "seeds_tried": 8, "k1_in_band": 1, "pick": 7}])

    monkeypatch.setattr(delta_rule, "find_paper_delta", stand_in)
    out = tmp_path / "table.json"
    args = _parser().parse_args(["cartpole", "--search-delta", "--trials", "1", "--max-steps", "10",
                                 "--learning-steps", "50", "--json", str(out), "--quiet"])
    assert args.func(args) == 0
    result = json.loads(out.read_text())
    assert (result["setup"]["perturbation_scale"], result["setup"]["perturbation_seed"]) == (2.0, 7)
    assert result["setup"]["operating_point"] == "custom"
    assert result["delta_search"]["pick"] == {"perturbation": "absolute", "scale": 2.0, "seed": 7}
