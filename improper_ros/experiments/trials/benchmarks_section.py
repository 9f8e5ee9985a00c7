"""BENCHMARKS.md's section on trials across workers, from bench/parallel_trials.py's JSON."""

from __future__ import annotations

import json
from pathlib import Path


def parallel_trials_lines(path: Path | None) -> list[str]:
    lines = ["## Paper trials across workers (bench/parallel_trials.py)", ""]
    if path is None or not path.is_file():
        return [*lines, "Not measured in this run (`make bench` runs it).", ""]
    result = json.loads(path.read_text())
    wall = result["wall_seconds"]
    met = "met" if result["speedup"] >= result["target_speedup"] else "not met"
    lines += [f"From `{path}`, written by `{result['command']}` on {result['cpus']} CPUs: the {result['size']} size "
              f"({result['tasks']} tasks, cases: {result['cases']}"
              f"{'' if result.get('tables', True) else ', without the tables'}), each run on fresh worker processes, "
              "no cache.", "",
              "| workers | wall time | speed-up |", "|---|---|---|",
              f"| 1 | {wall['1']:.0f} s | 1.00x |", f"| 2 | {wall['2']:.0f} s | {result['speedup']:.2f}x |", "",
              f"Target: at least {result['target_speedup']:.1f}x with 2 workers: {met}. The two summaries are "
              f"{'identical' if result['identical'] else 'NOT identical'} but for timings.", ""]
    full = result.get("full")
    if full:
        lines += [f"Full size, case `{full['case']}` on {full['workers']} workers: {full['wall_seconds']:.0f} s wall "
                  f"({full['task_seconds']:.0f} task-seconds)."]
        extrapolated = full.get("extrapolated")
        if extrapolated:
            scope = "the whole full size" if result["cases"] == "all" else "the full size of this run's cases"
            lines += [f"Estimate for {scope} (this case's full/quick ratio "
                      f"{extrapolated['ratio_full_to_quick']:.1f}x applied to the quick run's task-seconds, at the "
                      f"measured 2-worker efficiency {full['efficiency_2_workers']:.2f}): about "
                      f"{extrapolated['task_seconds'] / 3600:.1f} task-hours, "
                      f"{extrapolated['wall_seconds_2_workers'] / 3600:.1f} h wall on 2 workers. The ratio differs "
                      "between cases (their paper budgets do), so this is an estimate, not a measurement."]
        lines += [""]
    return lines
