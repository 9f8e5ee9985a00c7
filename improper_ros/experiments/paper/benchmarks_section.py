"""BENCHMARKS.md's section on the paper's experiments, from `experiment paper`'s summary.json."""

from __future__ import annotations

from typing import Any

from improper_ros.experiments.paper.report import (
    CONVERGENCE_RULE,
    baseline_table,
    convergence_table,
    delay_lines,
    exp3_lines,
    falls_lines,
    path_graph_lines,
)


def paper_lines(summary: dict[str, Any]) -> list[str]:
    """The convergence table, the baselines and, when the run had them, the two tables."""
    cpu = f", {summary['cpu_seconds']:.0f} s CPU" if "cpu_seconds" in summary else ""
    lines = [f"The {summary['size']} size, {summary.get('seconds', 0):.0f} s wall time{cpu}.",
             "", CONVERGENCE_RULE, "", *convergence_table(summary["cases"]), "",
             "### Baselines (tail mean backlog, lower is better; chain: V(s_1), higher is better)", "",
             *baseline_table(summary["cases"]), "", *exp3_lines(summary["cases"])]
    if "delay_table" in summary:
        lines += ["", "### Path-graph mean packet delays", "", *delay_lines(summary["delay_table"]), "",
                  *path_graph_lines(summary["cases"], summary["delay_table"], summary.get("path4_analysis"))]
    if "falls_table" in summary:
        lines += ["", "### Cartpole falls", "", *falls_lines(summary["falls_table"])]
    return lines
