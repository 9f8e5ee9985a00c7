"""`improper-ros evaluate BAG --out DIR [--json]` writes the report; damage is a warning."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from test_evaluate_report_numbers import write_mixer_bag

REPO = Path(__file__).resolve().parents[1]


def _evaluate(*args: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "improper_ros.cli", "evaluate", *args]
    return subprocess.run(command, capture_output=True, text=True, cwd=REPO, timeout=120)


def _bag(path: Path, ticks: int) -> None:
    write_mixer_bag(
        path,
        probabilities=[[0.25, 0.75]] * ticks,
        selected=[1] * ticks,
        rewards=[-2.0] * ticks,
        states=[[1.0, 1.0]] * ticks,
        state_names=["q0", "q1"],
    )


def test_json_summary_on_stdout_and_files_on_disk(tmp_path: Path) -> None:
    _bag(tmp_path / "bag", 8)

    result = _evaluate(str(tmp_path / "bag"), "--out", str(tmp_path / "out"), "--json")

    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["usage"] == {"serve0": 0.0, "serve1": 1.0}
    assert summary["mean_reward"] == -2.0
    assert (tmp_path / "out" / "report.md").exists()


def test_truncated_bag_reports_salvaged_part_without_traceback(tmp_path: Path) -> None:
    _bag(tmp_path / "bag", 3000)
    (file,) = (tmp_path / "bag").glob("*.mcap")
    file.write_bytes(file.read_bytes()[:-5000])

    result = _evaluate(str(tmp_path / "bag"), "--out", str(tmp_path / "out"))

    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    assert "salvaged" in result.stderr and file.name in result.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["damage"]
