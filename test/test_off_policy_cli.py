"""`improper-ros evaluate BAG --candidate ...` prints the off-policy table or JSON, with the ESS warning."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from test_evaluate_report_numbers import write_mixer_bag

REPO = Path(__file__).resolve().parents[1]
TICKS = 600


def _evaluate(*args: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "improper_ros.cli", "evaluate", *args]
    return subprocess.run(command, capture_output=True, text=True, cwd=REPO, timeout=120)


def _bag(path: Path) -> None:
    selected = np.random.default_rng(0).integers(0, 2, TICKS)
    write_mixer_bag(
        path,
        probabilities=[[0.5, 0.5]] * TICKS,
        selected=selected.tolist(),
        rewards=(-1.0 - selected).tolist(),  # serving controller 1 costs more: the value depends on the mixture
        states=[[0.0, 0.0]] * TICKS,
        state_names=["q0", "q1"],
    )


def test_json_has_one_estimate_per_candidate_and_warns_for_the_extreme_one(tmp_path: Path) -> None:
    _bag(tmp_path / "bag")

    result = _evaluate(
        str(tmp_path / "bag"), "--candidate", "0.5", "0.5", "--candidate", "0.02", "0.98", "--segment", "10", "--json"
    )

    assert result.returncode == 0, result.stderr
    output = json.loads(result.stdout)
    logging, extreme = output["estimates"]
    assert output["ticks"] == TICKS and output["controllers"] == ["serve0", "serve1"]
    assert logging["segments"] == TICKS // 10 and logging["warning"] is None
    # with the logging mixture as candidate every weight is 1: the estimate is the mean discounted segment return
    assert logging["ess"] == TICKS // 10
    assert logging["pdis_interval"][0] <= logging["pdis"] <= logging["pdis_interval"][1]
    assert extreme["warning"] and "effective sample size" in extreme["warning"]


def test_table_names_the_estimators_and_the_warning(tmp_path: Path) -> None:
    _bag(tmp_path / "bag")

    result = _evaluate(str(tmp_path / "bag"), "--candidate", "0.3", "0.7", "--candidate", "0.01", "0.99")

    assert result.returncode == 0, result.stderr
    header, *rows = [line for line in result.stdout.splitlines() if line.strip()][1:]
    assert "PDIS [95% CI]" in header and "WIS [95% CI]" in header and "ESS" in header
    assert rows[0].startswith("0.3 0.7") and rows[1].startswith("0.01 0.99")
    assert "effective sample size" in rows[1]


def test_candidate_of_the_wrong_size_and_missing_out_are_usage_errors(tmp_path: Path) -> None:
    _bag(tmp_path / "bag")

    wrong = _evaluate(str(tmp_path / "bag"), "--candidate", "1.0")
    neither = _evaluate(str(tmp_path / "bag"))

    assert wrong.returncode == 2 and "candidate needs 2 probabilities" in wrong.stderr
    assert neither.returncode == 2 and "--out is required" in neither.stderr
