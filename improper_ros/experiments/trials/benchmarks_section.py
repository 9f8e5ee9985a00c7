"""BENCHMARKS.md's section on trials across workers, from bench/parallel_trials.py's JSON."""

from __future__ import annotations

from typing import Any


def parallel_trials_lines(result: dict[str, Any]) -> list[str]:
    """1 against 2 workers side by side, and the full-size case with its extrapolation when the run had one."""
    wall = result["wall_seconds"]
    met = "met" if result["speedup"] >= result["target_speedup"] else "not met"
    lines = [f"On {result['cpus']} CPUs: the {result['size']} size ({result['tasks']} tasks, cases: {result['cases']}"
             f"{'' if result.get('tables', True) else ', without the tables'}), each run on fresh worker processes, "
             "no cache.", "",
             "| workers | wall time | speed-up |", "|---|---|---|",
             f"| 1 | {wall['1']:.0f} s | 1.00x |", f"| 2 | {wall['2']:.0f} s | {result['speedup']:.2f}x |", "",
             f"Target: at least {result['target_speedup']:.1f}x with 2 workers: {met}. The two summaries are "
             f"{'identical' if result['identical'] else 'NOT identical'} but for timings."]
    balance = result.get("load_balance")
    if balance:
        longest = balance["longest_task"]
        lines += ["", f"Load balance, from the 1-worker run's task times: {balance['task_seconds']:.0f} task-seconds; "
                  f"the longest task {longest['seconds']:.0f} s (`{longest['label']}`); the longest chain of tasks "
                  f"that run one after another (a stage's longest task, then its longest follow-up) "
                  f"{balance['critical_path_seconds']:.0f} s. So {balance['workers']} workers need at least "
                  f"{balance['shortest_wall_seconds']:.0f} s: at most {balance['best_speedup']:.2f}x."]
    full = result.get("full")
    if full:
        lines += ["", f"Full size, case `{full['case']}` on {full['workers']} workers: {full['wall_seconds']:.0f} s "
                  f"wall ({full['task_seconds']:.0f} task-seconds)."]
        extrapolated = full.get("extrapolated")
        if extrapolated:
            scope = "the whole full size" if result["cases"] == "all" else "the full size of this run's cases"
            lines += [f"Estimate for {scope} (this case's full/quick ratio "
                      f"{extrapolated['ratio_full_to_quick']:.1f}x applied to the quick run's task-seconds, at the "
                      f"measured 2-worker efficiency {full['efficiency_2_workers']:.2f}): about "
                      f"{extrapolated['task_seconds'] / 3600:.1f} task-hours, "
                      f"{extrapolated['wall_seconds_2_workers'] / 3600:.1f} h wall on 2 workers. The ratio differs "
                      "between cases (their paper budgets do), so this is an estimate, not a measurement."]
    return lines
