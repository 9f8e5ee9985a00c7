"""`improper-ros demo robot`: the diff-drive robot, three path followers and the mixer on a timer, as ROS processes."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from improper_ros.envs.courses import COURSES
from improper_ros.experiments.cli.demo_runner import run_demo


def register_robot_demo(demos: Any) -> None:
    robot = demos.add_parser("robot", help="diff-drive robot on a course, three path followers mixed on a 20 Hz timer")
    robot.add_argument("--course", choices=COURSES, default="chicane")
    robot.add_argument("--course-file", type=Path, default=None,
                       help="a YAML or CSV of x, y waypoints: a course of one's own instead of --course "
                            "(config/courses/l_track.yaml is an example)")
    robot.add_argument("--sim-seconds", type=float, default=300.0, help="sim time to run (default 300)")
    robot.add_argument("--real-time-factor", type=float, default=5.0, help="sim seconds per wall second (default 5)")
    robot.add_argument("--seed", type=int, default=0)
    robot.add_argument("--grid-step", type=float, default=0.5, help="grid of the best fixed mixture (default 0.5)")
    robot.add_argument("--eval-seconds", type=float, default=30.0, help="sim seconds per policy in the table")
    robot.add_argument("--runs", type=Path, default=Path("runs"), help="folder for runs/<timestamp>/")
    robot.add_argument("--domain-id", type=int, default=None,
                       help="ROS_DOMAIN_ID for the demo's graph (default: derived from the pid, 100-199)")
    robot.add_argument("--json", action="store_true", help="print the summary as JSON")
    robot.set_defaults(func=run_robot)


def run_robot(args: argparse.Namespace) -> int:
    from improper_ros.experiments.demos.robot_demo import run_robot_demo

    if args.sim_seconds <= 0 or args.real_time_factor < 0 or not 0 < args.grid_step <= 1 or args.eval_seconds <= 0:
        print("error: --sim-seconds, --grid-step (0, 1] and --eval-seconds must be positive, "
              "--real-time-factor non-negative", file=sys.stderr)
        return 2
    if args.course_file is not None:
        from improper_ros.envs.course_file import CourseFileError, load_course_file

        try:
            load_course_file(args.course_file)
        except CourseFileError as error:
            print(f"error: --course-file: {error}", file=sys.stderr)
            return 2
    command = " ".join(["improper-ros", "demo", "robot", *sys.argv[3:]])

    def lines(summary: dict[str, Any]) -> list[str]:
        rate = summary["sim_per_wall"]
        return [f"run: {summary['run_dir']}",
                f"{'unknown' if rate is None else f'{rate:.2f}'} sim s per wall s (the simulator's clock)",
                f"report: {summary['run_dir']}/report.md"]

    return run_demo(args, lambda domain: run_robot_demo(
        args.sim_seconds, args.course, args.real_time_factor, args.runs, domain, seed=args.seed,
        grid_step=args.grid_step, eval_seconds=args.eval_seconds, command=command,
        course_file=args.course_file.resolve() if args.course_file else None), lines)
