"""Where the robot graph's time goes: CPU s, wake-ups and callbacks per sim second per process, before and after.

    AMENT_PREFIX_PATH=$PWD/.venv .venv/bin/python bench/robot_graph_profile.py --rounds 3 \
        --json build/robot_graph_profile.json

Runs the robot demo's graph (recorder on) from a baseline commit ("before") and from this checkout
("after") in interleaved rounds; experiments/robot/graph_profile.py says what is measured and how.
`--markdown JSON` prints the BENCHMARKS.md section rendered from a JSON this script wrote
(experiments/robot/graph_profile_section.py; registered in experiments/benchmarks/registry.py).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.experiments.benchmarks.results_file import (  # noqa: E402
    add_output_arguments,
    printed_markdown,
    write_results,
)
from improper_ros.experiments.robot.graph_profile import run_profiles  # noqa: E402
from improper_ros.experiments.robot.graph_profile_section import profile_lines  # noqa: E402

BASELINE = "b201249"  # main before issue 26's speed work (the recorder that loses nothing merged)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-seconds", type=float, default=60.0, help="sim seconds per run")
    parser.add_argument("--real-time-factor", type=float, default=5.0)
    parser.add_argument("--rounds", type=int, default=1, help="interleaved rounds per variant")
    parser.add_argument("--baseline", default=BASELINE,
                        help=f"git commit measured as 'before' (default {BASELINE}); '' measures this tree only")
    parser.add_argument("--warmup", type=float, default=5.0, help="sim seconds before the window starts")
    parser.add_argument("--domain-id", type=int, default=88, help="the first of two ROS domains")
    add_output_arguments(parser)
    args = parser.parse_args()
    if printed_markdown(args, profile_lines):
        return 0
    data = run_profiles(args.sim_seconds, args.real_time_factor, args.rounds, args.baseline, args.domain_id,
                        args.warmup)
    data["command"] = " ".join(["bench/robot_graph_profile.py", *sys.argv[1:]])
    write_results(args.json, data)
    print("\n".join(profile_lines(data)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
