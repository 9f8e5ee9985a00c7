"""`experiment paper --tiny` runs the whole pipeline in seconds and writes sane outputs."""

from __future__ import annotations

import argparse
import json
import math

from improper_ros.experiments.cli import paper as paper_cli
from improper_ros.experiments.paper.cases import CASES


def test_tiny_pipeline_writes_report_summary_and_plots(tmp_path) -> None:
    parser = argparse.ArgumentParser(prog="improper-ros experiment")
    paper_cli.register(parser.add_subparsers(dest="experiment", required=True))
    args = parser.parse_args(["paper", "--out", str(tmp_path), "--tiny", "--quiet"])
    assert args.func(args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary["cases"]) == {c.name for c in CASES}
    for name, result in summary["cases"].items():
        assert (tmp_path / f"{name}.png").stat().st_size > 1000
        for variant in ("default", "paper"):
            block = result[variant]
            assert 0.0 <= block["c_T"] <= 1.0
            assert all(0.0 <= c <= 1.0 for c in block["c_t"])
            assert all(a >= b - 1e-12 for a, b in zip(block["c_t"], block["c_t"][1:], strict=False))  # non-increasing
            assert math.isclose(sum(block["final"]), 1.0, abs_tol=1e-6)
        assert result["paper_budget"] > 0
        for phase in result["phases"]:  # one per rate phase; a ratio only where the default got there
            assert phase["paper_budget"] > 0 and phase["end"] > phase["start"]
            assert (phase["speedup"] is None) == (phase["default"]["median_hit"] is None)
    assert len(summary["cases"]["spge_two_queue_varying"]["phases"]) == 3
    for row in summary["delay_table"]["rows"].values():
        assert 0.0 < row["mean"] < 100.0
    for row in summary["falls_table"]["rows"].values():
        assert 0 <= row["falls"] <= summary["falls_table"]["setup"]["trials"]
    report = (tmp_path / "report.md").read_text()
    for heading in ("Steps to the paper's end state", "Baselines", "mean packet delays", "Cartpole falls",
                    "Chain MDP", "Discrepancies"):
        assert heading in report
