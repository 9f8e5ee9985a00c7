"""`experiment paper --tiny` runs the whole pipeline in seconds; its report states the run's numbers.

Two runs of different sizes and seeds (all cases with the tiny size's trials and seed 0; three cases
with one more trial and seed 1): every number checked in report.md is the one in that run's
summary.json, and those numbers differ between the runs where the seeds and sizes differ, which a
report with fixed sentences could not do.
"""

from __future__ import annotations

import argparse
import json
import math
import re
from pathlib import Path
from typing import Any

import pytest

from improper_ros.experiments.cli import paper as paper_cli
from improper_ros.experiments.paper.cases import CASES, SIZE_SETTINGS


def _run(out: Path, *extra: str) -> tuple[dict[str, Any], str]:
    parser = argparse.ArgumentParser(prog="improper-ros experiment")
    paper_cli.register(parser.add_subparsers(dest="experiment", required=True))
    args = parser.parse_args(["paper", "--out", str(out), "--tiny", "--quiet", *extra])
    assert args.func(args) == 0
    return json.loads((out / "summary.json").read_text()), (out / "report.md").read_text()


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[dict[str, Any], str, Path]]:
    first, second = tmp_path_factory.mktemp("seed0"), tmp_path_factory.mktemp("seed1")
    trials = SIZE_SETTINGS["tiny"].trials + 1
    return {
        "a": (*_run(first), first),
        "b": (*_run(second, "--seed", "1", "--trials", str(trials), "--cases", "nac_equal_rates", "spge_path4",
                    "nac_unequal_rates"), second),
    }


def _row(report: str, case: str, phase_prefix: str = "") -> str:
    return next(line for line in report.splitlines() if line.startswith(f"| {case} |") and phase_prefix in line)


def test_tiny_pipeline_writes_report_summary_and_plots(runs) -> None:
    summary, report, out = runs["a"]
    assert set(summary["cases"]) == {c.name for c in CASES}
    for name, result in summary["cases"].items():
        assert (out / f"{name}.png").stat().st_size > 1000
        for variant in ("default", "paper"):
            block = result[variant]
            assert 0.0 <= block["c_T"] <= 1.0
            assert all(0.0 <= c <= 1.0 for c in block["c_t"])
            assert all(a >= b - 1e-12 for a, b in zip(block["c_t"], block["c_t"][1:], strict=False))  # non-increasing
            assert math.isclose(sum(block["final"]), 1.0, abs_tol=1e-6)
        for phase in result["phases"]:  # one per rate phase; a ratio only where the default got there
            assert phase["paper_budget"] > 0 and phase["end"] > phase["start"]
            assert (phase["speedup"] is None) == (phase["default"]["median_hit"] is None)
    assert len(summary["cases"]["spge_two_queue_varying"]["phases"]) == 3
    for heading in ("Steps to the paper's end state", "Baselines", "mean packet delays", "Cartpole falls",
                    "Chain MDP", "Discrepancies"):
        assert heading in report


@pytest.mark.parametrize("run", ["a", "b"])
def test_report_numbers_are_the_runs_json(runs, run: str) -> None:
    summary, report, _ = runs[run]
    for name, result in summary["cases"].items():
        phase = result["phases"][0]
        hits = phase["default"]["hits"]
        median = phase["default"]["median_hit"]
        steps = f"{median:.0f}" if median is not None else f"> {phase['end'] - phase['start']:.3g}"
        cells = [c.strip() for c in _row(report, name).split("|")]
        assert cells[5].startswith(f"{steps} ({sum(h is not None for h in hits)}/{len(hits)}"), (name, cells[5])
        assert cells[9] == f"{result['default']['c_T']:.3f}" and cells[10] == f"{result['paper']['c_T']:.3f}"
    for controller, row in summary["delay_table"]["rows"].items():
        assert f"| {controller} | {row['mean']:.2f} | {row['std']:.2f} | {row['stderr']:.2f} |" in report
    for row in summary["falls_table"]["rows"].values():
        assert f"| {row['mean_steps']:.1f} | {row['falls']} of {summary['falls_table']['setup']['trials']} |" in report
    mer = summary["path4_analysis"]["mer"]
    assert (f"paired rollouts of {summary['path4_analysis']['rollout_length']} steps" in report
            and f"beats MW's by {mer['mean']:.0f} +- {mer['stderr']:.0f}; paired std {mer['paired_std']:.0f}, "
                f"unpaired std {mer['unpaired_std']:.0f}" in report)
    reached = sum(h is not None for h in summary["cases"]["spge_path4"]["phases"][0]["default"]["hits"])
    trials = len(summary["cases"]["spge_path4"]["phases"][0]["default"]["hits"])
    assert f"{reached} of {trials} trials enter and hold pi(MER)" in report
    assert f"Total wall time {summary['seconds']:.0f} s" in report


def test_the_two_runs_report_different_numbers(runs) -> None:
    (a, report_a, _), (b, report_b, _) = runs["a"], runs["b"]
    assert len(a["cases"]["nac_equal_rates"]["default"]["finals"]) + 1 == len(b["cases"]["nac_equal_rates"]
                                                                                ["default"]["finals"])
    assert _row(report_a, "nac_equal_rates") != _row(report_b, "nac_equal_rates")
    assert a["path4_analysis"]["mer"]["mean"] != b["path4_analysis"]["mer"]["mean"]
    assert a["delay_table"]["rows"]["mer"]["mean"] != b["delay_table"]["rows"]["mer"]["mean"]
    numbers = re.compile(r"beats MW's by (-?\d+)")
    assert numbers.search(report_a).group(1) != numbers.search(report_b).group(1)
