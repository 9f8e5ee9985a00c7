"""`improper-ros demo queue`: the main job, as real ROS processes."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from improper_ros.experiments.cli.demo_runner import run_demo


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("demo", help="run a demo as ROS processes, record a bag, write a report")
    demos = parser.add_subparsers(dest="demo", required=True)
    queue = demos.add_parser("queue", help="two-queue system, serve:0 and serve:1, mixed online by the mixer")
    queue.add_argument("--steps", type=int, default=20_000, help="simulated slots (default 20000)")
    queue.add_argument("--seed", type=int, default=0)
    queue.add_argument("--runs", type=Path, default=Path("runs"), help="folder for runs/<timestamp>/")
    queue.add_argument("--domain-id", type=int, default=None,
                       help="ROS_DOMAIN_ID for the demo's graph (default: derived from the pid, 100-199)")
    queue.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    queue.add_argument("--json", action="store_true", help="print the summary as JSON")
    queue.set_defaults(func=run)
    from improper_ros.experiments.cli.robot import register_robot_demo

    register_robot_demo(demos)
    try:
        from improper_ros.experiments.cli.cartpole import register_demo
    except ImportError:
        return
    register_demo(demos)


def run(args: argparse.Namespace) -> int:
    from improper_ros.experiments.demos.queue_demo import run_queue_demo

    def lines(summary: dict[str, Any]) -> list[str]:
        probs = ", ".join(f"{k}={v:.3f}" for k, v in summary.get("final_probabilities", {}).items())
        return [f"run: {summary['run_dir']}", f"final probabilities: {probs}",
                f"mean backlog (last 20%): {summary.get('mean_backlog')}", f"report: {summary['run_dir']}/report.md"]

    return run_demo(args, lambda domain: run_queue_demo(args.steps, args.runs, domain, seed=args.seed,
                                                        storage=args.storage), lines)
