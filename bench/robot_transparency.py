"""Is the mixer transparent? Each robot follower alone against the same follower behind a one-hot mixture, over ROS.

    .venv/bin/python bench/robot_transparency.py --json build/robot_transparency.json

For every follower of config/robot_demo.yaml on both built-in courses, two graphs of real processes on a
private ROS domain, sim time at --real-time-factor:

- alone: diffdrive_sim and the follower, its command remapped straight onto cmd_vel (no mixer);
- through the mixer: diffdrive_sim, the three followers and the mixer (algorithm fixed, one-hot
  fixed_probabilities on the follower, 20 Hz sim-time timer as in the demo) forwarding onto cmd_vel, once
  per --forwarding mode (on_arrival, the default; per_tick, the sample-and-hold it replaced).

An independent listener in this process takes the course (nav_msgs/Path, transient local) and odom, and
measures the cross-track error of every odom message stamped in [t0 + --warmup, t0 + --warmup + --window)
sim seconds by projecting its position onto the received course, where t0 is the stamp of the first odom
message moving faster than 0.1 m/s: the robot's start, so that both runs measure the same stretch of
course (through the mixer the first command needs one more node to discover the graph, and while it does
the simulator's clock runs at --real-time-factor: several sim seconds at rest on a loaded machine).
Departures are the `done` messages that were true in the window. The verdict per row is the issue's:
mean |cte| through the mixer within 10 % of the follower alone's, or within 0.005 m, whichever allows
more. `--markdown` prints the section rendered from a JSON file this script wrote.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Any

from tqdm import tqdm

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.envs.courses import COURSES  # noqa: E402
from improper_ros.experiments.benchmarks.results_file import (  # noqa: E402
    add_output_arguments,
    printed_markdown,
    write_results,
)
from improper_ros.experiments.robot.ros_tracking import FOLLOWERS, Tracking  # noqa: E402
from improper_ros.experiments.robot.ros_tracking import run_graph as ros_run_graph  # noqa: E402
from improper_ros.experiments.robot.transparency_section import (  # noqa: E402
    ABSOLUTE,
    RELATIVE,
    transparency_lines,
)

FORWARDING = ("on_arrival", "per_tick")
WARMUP, WINDOW, REAL_TIME_FACTOR = 30.0, 100.0, 5.0


def allowed(alone: float) -> float:
    return max(RELATIVE * alone, ABSOLUTE)


def run_graph(course: str, follower: str, forwarding: str | None, domain_id: int, logs: Path,
              warmup: float = WARMUP, window: float = WINDOW,
              real_time_factor: float = REAL_TIME_FACTOR) -> Tracking:
    """One run: `follower` alone (forwarding None) or behind a one-hot mixture forwarding that way."""
    mixer_args = None
    if forwarding is not None:
        one_hot = [1.0 if name == follower else 0.0 for name in FOLLOWERS]
        mixer_args = ["-p", "algorithm:=fixed", "-p", f"fixed_probabilities:={one_hot}",
                      "-p", f"forwarding:={forwarding}"]
    return ros_run_graph(course, follower, mixer_args, domain_id, logs, warmup, window, real_time_factor)


def measure(courses: list[str], followers: list[str], modes: list[str], domain_id: int, logs: Path,
            warmup: float, window: float, real_time_factor: float) -> list[dict[str, Any]]:
    rows = []
    runs = [(c, f, m) for c in courses for f in followers for m in [None, *modes]]
    results: dict[tuple[str, str, str | None], Tracking] = {}
    for course, follower, mode in tqdm(runs, desc="transparency runs", unit="run"):
        results[course, follower, mode] = run_graph(course, follower, mode, domain_id,
                                                    logs / course / follower / (mode or "alone"),
                                                    warmup, window, real_time_factor)
    for course in courses:
        for follower in followers:
            alone = results[course, follower, None]
            row: dict[str, Any] = {"course": course, "follower": follower, "alone": asdict(alone),
                                   "allowed": allowed(alone.mean_abs_cte)}
            for mode in modes:
                through = results[course, follower, mode]
                row[mode] = {**asdict(through),
                             "difference": through.mean_abs_cte - alone.mean_abs_cte,
                             "transparent": abs(through.mean_abs_cte - alone.mean_abs_cte)
                             <= allowed(alone.mean_abs_cte)}
            rows.append(row)
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--courses", nargs="+", default=list(COURSES), choices=list(COURSES))
    parser.add_argument("--followers", nargs="+", default=list(FOLLOWERS), choices=list(FOLLOWERS))
    parser.add_argument("--forwarding", nargs="+", default=list(FORWARDING), choices=list(FORWARDING))
    parser.add_argument("--warmup", type=float, default=WARMUP, help="sim seconds before the window")
    parser.add_argument("--window", type=float, default=WINDOW, help="sim seconds measured")
    parser.add_argument("--real-time-factor", type=float, default=REAL_TIME_FACTOR)
    parser.add_argument("--domain-id", type=int, default=97)
    parser.add_argument("--logs", type=Path, default=Path("build/robot_transparency_logs"))
    add_output_arguments(parser)
    args = parser.parse_args()
    if printed_markdown(args, transparency_lines):
        return 0
    rows = measure(args.courses, args.followers, args.forwarding, args.domain_id, args.logs, args.warmup,
                   args.window, args.real_time_factor)
    data = {"command": "bench/robot_transparency.py " + " ".join(sys.argv[1:]), "warmup": args.warmup,
            "window": args.window, "real_time_factor": args.real_time_factor, "forwarding": args.forwarding,
            "rows": rows}
    write_results(args.json, data)
    print("\n".join(transparency_lines(data)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
