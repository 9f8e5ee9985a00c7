"""The paper pipeline's trials on 1 and on 2 local worker processes, side by side: wall time and the
speed-up, with the two summaries compared (they must be identical but for timings), and the work's load
balance as the 1-worker run measured it (its task-seconds, the longest task, the longest chain of tasks
that must run one after another); and one case at the full size, with the full run's total extrapolated
from it.

    python bench/parallel_trials.py --json build/parallel_trials.json            # quick size, as make bench
    python bench/parallel_trials.py --size tiny --full-case none --json /tmp/t.json   # seconds, a smoke run

Extrapolation: the full/quick ratio of the measured case's task-seconds (the workers' wall time summed
over its trials), times the quick run's task-seconds of all cases and tables, divided by the workers'
measured parallel efficiency. An estimate, labelled as one in BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from improper_ros.experiments.paper.pipeline import run_paper, without_timings
from improper_ros.experiments.trials.engine import default_workers

TARGET_SPEEDUP = 1.8


def timed_run(size: str, workers: int, cases: list[str] | None, tables: bool = True) -> tuple[float, dict[str, Any]]:
    with tempfile.TemporaryDirectory() as out:
        began = time.perf_counter()
        summary = run_paper(Path(out), size, cases, tables=tables, workers=workers, cache=False)
        return time.perf_counter() - began, summary


def load_balance(engine: dict[str, Any], workers: int) -> dict[str, Any]:
    """How far `workers` can spread this work: no run is shorter than its critical path or than its
    task-seconds shared evenly, so task-seconds over the larger of the two bounds the speed-up."""
    total, critical = engine["task_seconds"], engine["critical_path_seconds"]
    bound = max(critical, total / workers)
    return {"task_seconds": total, "longest_task": engine["longest_task"], "critical_path_seconds": critical,
            "workers": workers, "shortest_wall_seconds": bound, "best_speedup": total / bound}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", default="quick", choices=("tiny", "quick", "full"))
    parser.add_argument("--cases", nargs="+", default=None, help="only these cases (default: all)")
    parser.add_argument("--full-case", default="nac_equal_rates",
                        help="the case measured at the full size ('none': skip)")
    parser.add_argument("--no-tables", action="store_true", help="without the delay and falls tables")
    parser.add_argument("--json", type=Path, required=True)
    args = parser.parse_args(argv)

    one_seconds, one = timed_run(args.size, 1, args.cases, not args.no_tables)
    two_seconds, two = timed_run(args.size, 2, args.cases, not args.no_tables)
    result: dict[str, Any] = {
        "command": "python " + " ".join(["bench/parallel_trials.py", *(argv if argv is not None else sys.argv[1:])]),
        "size": args.size, "cases": args.cases or "all", "tables": not args.no_tables, "cpus": default_workers(),
        "wall_seconds": {"1": one_seconds, "2": two_seconds}, "speedup": one_seconds / two_seconds,
        "target_speedup": TARGET_SPEEDUP, "identical": without_timings(one) == without_timings(two),
        "tasks": one["engine"]["tasks"], "task_seconds": {"1": one["engine"]["task_seconds"],
                                                           "2": two["engine"]["task_seconds"]},
        "case_task_seconds": {name: case["seconds"] for name, case in one["cases"].items()},
        "load_balance": load_balance(one["engine"], workers=2),
    }
    if args.full_case != "none":
        full_seconds, full = timed_run("full", 2, [args.full_case], tables=False)
        quick_case = one["cases"].get(args.full_case, {}).get("seconds")
        full_case = full["cases"][args.full_case]["seconds"]
        efficiency = one["engine"]["task_seconds"] / (2 * two_seconds)
        result["full"] = {"case": args.full_case, "workers": 2, "wall_seconds": full_seconds,
                          "task_seconds": full_case, "efficiency_2_workers": efficiency}
        if quick_case:
            ratio = full_case / quick_case
            result["full"]["extrapolated"] = {
                "ratio_full_to_quick": ratio, "task_seconds": ratio * one["engine"]["task_seconds"],
                "wall_seconds_2_workers": ratio * one["engine"]["task_seconds"] / (2 * efficiency)}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=1))
    print(json.dumps({k: result[k] for k in ("wall_seconds", "speedup", "identical")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
