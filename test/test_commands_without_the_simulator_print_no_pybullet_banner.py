"""pybullet prints "pybullet build time: ..." when it is imported; `improper-ros` imports it only for a command
that simulates, so `--help`, `bag`, `evaluate` and `sweep` print no banner (the cartpole experiment does)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from test_bag_cli_info import _write_selected
from test_evaluate_cli import _bag

REPO = Path(__file__).resolve().parents[1]
BANNER = "pybullet build time"


def _improper_ros(*args: str) -> subprocess.CompletedProcess:
    done = subprocess.run([sys.executable, "-m", "improper_ros.cli", *args], capture_output=True, text=True,
                          cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stderr
    return done


def test_a_command_that_simulates_prints_the_banner_where_this_test_looks() -> None:
    done = _improper_ros("experiment", "cartpole", "--trials", "1", "--max-steps", "5", "--learning-steps", "10",
                         "--quiet")
    assert BANNER in done.stdout + done.stderr


@pytest.mark.parametrize("command", [["--help"], ["bag", "--help"], ["evaluate", "--help"], ["learn", "--help"],
                                     ["sweep", "--help"], ["bench", "--help"], ["demo", "--help"],
                                     ["experiment", "paper", "--help"]])
def test_help_prints_no_banner(command: list[str]) -> None:
    done = _improper_ros(*command)
    assert "usage: improper-ros" in done.stdout
    assert BANNER not in done.stdout + done.stderr


def test_bag_evaluate_and_sweep_print_no_banner(tmp_path: Path) -> None:
    _write_selected(tmp_path / "selected", 30)
    _bag(tmp_path / "mixer", 8)
    grid = tmp_path / "grid.yaml"
    grid.write_text("cases: [nac_equal_rates]\nsteps: 1000\nseeds: 1\nsettings: {actor_step_size: [0.1]}\n")
    for command in (["bag", "info", str(tmp_path / "selected")],
                    ["evaluate", str(tmp_path / "mixer"), "--out", str(tmp_path / "report")],
                    ["sweep", str(grid), "--quiet", "--workers", "0"]):
        done = _improper_ros(*command)
        assert done.stdout.strip(), command  # it ran and said something
        assert BANNER not in done.stdout + done.stderr, command
