"""`improper-ros bench`: write BENCHMARKS.md; `bench latency` if that bench is installed.

register(subparsers) takes the top-level subparsers (improper_ros.cli).
"""

from __future__ import annotations

import argparse
from pathlib import Path

LATENCY_CANDIDATES = (Path("build/latency.json"), Path("bench/latency.json"))


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("bench", help="benchmarks: BENCHMARKS.md (paper table, latency, ticks/s)")
    parser.add_argument("--out", type=Path, default=Path("BENCHMARKS.md"))
    parser.add_argument("--paper-dir", type=Path, default=Path("build/paper"),
                        help="where `experiment paper` writes; run --quick there unless --reuse finds summary.json")
    parser.add_argument("--reuse", action="store_true", help="use an existing DIR/summary.json")
    parser.add_argument("--latency-json", type=Path, default=None,
                        help=f"latency bench output (default: first of {[str(p) for p in LATENCY_CANDIDATES]})")
    parser.add_argument("--ticks-script", type=Path, default=Path("bench/core_ticks_per_second.py"))
    parser.add_argument("--soak-json", type=Path, default=Path("build/soak.json"),
                        help="bench/soak.py output (make soak), included when the file exists")
    parser.add_argument("--ablation-json", type=Path, default=Path("build/ablation.json"),
                        help="bench/acil_ablation.py output (make bench runs it), included when the file exists")
    parser.add_argument("--throughput-json", type=Path, default=Path("build/demo_throughput.json"),
                        help="bench/demo_throughput.py output, included when the file exists")
    parser.add_argument("--robot-json", type=Path, default=Path("build/robot.json"),
                        help="bench/robot_mixture.py output (make bench runs it), included when the file exists")
    parser.add_argument("--dwell-json", type=Path, default=Path("build/dwell.json"),
                        help="bench/dwell_convergence.py output (make bench runs it), included when the file exists")
    parser.add_argument("--trials-json", type=Path, default=Path("build/parallel_trials.json"),
                        help="bench/parallel_trials.py output (make bench runs it), included when the file exists")
    parser.add_argument("--contextual-json", type=Path, default=Path("build/contextual.json"),
                        help="bench/contextual.py output (make bench runs it), included when the file exists")
    parser.set_defaults(func=run)
    benches = parser.add_subparsers(dest="bench")
    try:
        from improper_ros.experiments.demos.latency_bench import register as register_latency
    except ImportError:
        return
    register_latency(benches)


def run(args: argparse.Namespace) -> int:
    from improper_ros.experiments.paper.benchmarks import write_benchmarks
    from improper_ros.experiments.paper.pipeline import run_paper

    summary = args.paper_dir / "summary.json"
    if not (args.reuse and summary.is_file()):
        run_paper(args.paper_dir, "quick", cache=False)  # its wall time is reported: no cached trials
    latency = args.latency_json or next((p for p in LATENCY_CANDIDATES if p.is_file()), None)
    write_benchmarks(args.out, summary, latency, args.ticks_script, args.soak_json, args.ablation_json,
                     args.throughput_json, args.dwell_json, args.trials_json,
                     args.contextual_json, args.robot_json)
    print(f"wrote {args.out}")
    return 0
