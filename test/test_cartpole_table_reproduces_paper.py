"""The paper's cartpole table: two unstable gains, a learned mixture that balances.

The full 100-trial table runs in about 10 s here, so it is a test.
"""

from __future__ import annotations

import argparse
import json

import pytest

from improper_ros.experiments.cli import cartpole as cartpole_cli
from improper_ros.experiments.paper.cartpole_table import CartpoleExperimentConfig, run_corner, run_table


@pytest.mark.slow
def test_table_meets_the_must_show_targets() -> None:
    result = run_table(CartpoleExperimentConfig(trials=100), progress=False)
    assert result["K1"]["falls"] >= 30
    assert result["K2"]["falls"] >= 30
    assert result["learned"]["falls"] <= 2
    assert result["K_opt"]["falls"] == 0
    # learning started from pi(K1) = 0.9 and moved to a strict mixture
    assert 0.1 < result["learned"]["probabilities"][0] < 0.8
    assert result["setup"]["spectral_radius"]["K1"] > 1.0
    assert result["setup"]["spectral_radius"]["K2"] > 1.0


@pytest.mark.slow
def test_corner_scenario_ends_on_k_opt() -> None:
    result = run_corner(CartpoleExperimentConfig(learning_steps=100_000), progress=False)
    assert result["probabilities"][0] >= 0.9
    assert result["success"]


def test_cli_writes_the_documented_json(tmp_path) -> None:
    parser = argparse.ArgumentParser(prog="improper-ros experiment")
    cartpole_cli.register(parser.add_subparsers(dest="name", required=True))
    out = tmp_path / "table.json"
    args = parser.parse_args(
        ["cartpole", "--table", "--trials", "2", "--max-steps", "20",
         "--learning-steps", "300", "--json", str(out), "--quiet"]
    )
    assert args.func(args) == 0
    result = json.loads(out.read_text())
    for row in ("K1", "K2", "learned", "K_opt"):
        assert set(result[row]) >= {"mean_steps", "falls"}
        assert 0 <= result[row]["falls"] <= 2
        assert 0.0 < result[row]["mean_steps"] <= 20.0
    assert len(result["learned"]["probabilities"]) == 2
    assert result["learning"] == {"algorithm": "spge", "episodes": result["learning"]["episodes"],
                                  "steps": 300}
    assert result["learning"]["episodes"] >= 1


def test_cli_rejects_bad_settings(capsys) -> None:
    parser = argparse.ArgumentParser(prog="improper-ros experiment")
    cartpole_cli.register(parser.add_subparsers(dest="name", required=True))
    args = parser.parse_args(["cartpole", "--trials", "0", "--quiet"])
    assert args.func(args) == 2
    assert "trials" in capsys.readouterr().err
