"""The shipped robot learner through ROS: the issue's "Robot, through ROS" measurement.

    AMENT_PREFIX_PATH=$PWD/.venv .venv/bin/python bench/robot_learning_ros.py --json build/robot_learning_ros.json

Per course, the course's shipped configuration (config/robot_demo.yaml on the chicane,
config/robot_rounded_rectangle.yaml on the rounded rectangle: experiments/robot/twin.py), every node a
process on a private ROS domain, sim time at --real-time-factor:

- each follower alone, its command straight onto cmd_vel (no mixer), and each --fixed mixture
  (algorithm fixed) through the mixer: measured over --window sim s after a --warmup; beside each,
  the in-process twin (envs/diffdrive_mixing.py) over the same sim seconds from its start at rest
  (twin parity: the issue's 15 %);
- the mixer learning with the configuration's own learner, from its start, for --learn-seconds sim
  s from the robot's start: measured over the last --window sim s of that run. The learned mixture
  is the learner's answer in the checkpoint the mixer writes when it stops.

Every number comes from the independent listener of experiments/robot/ros_tracking.py (odom and
course, not the demo's own numbers). The verdict is the issue's: learned at most 0.80 x the best
follower alone, and within 15 % of the best fixed mixture measured here. experiments/robot/
learning_ros_section.py renders the BENCHMARKS.md section from the JSON (`--markdown JSON` prints it).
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
from improper_ros.experiments.robot.learning_ros_section import learning_ros_lines, verdicts  # noqa: E402
from improper_ros.experiments.robot.ros_tracking import FOLLOWERS, run_graph  # noqa: E402
from improper_ros.experiments.robot.twin import SHIPPED, learned_from_checkpoint, twin_window  # noqa: E402

# the in-process best fixed mixtures of the two courses (BENCHMARKS.md, bench/robot_learner.py) and uniform
FIXED = ("0.25,0,0.75", "0.25,0.75,0", "0,0.25,0.75", "0.333333,0.333333,0.333334")


def _mixture(text: str) -> list[float]:
    values = [float(v) for v in text.split(",")]
    if len(values) != len(FOLLOWERS) or min(values) < 0 or abs(sum(values) - 1.0) > 1e-5:
        raise argparse.ArgumentTypeError(f"{text!r}: {len(FOLLOWERS)} probabilities summing to 1")
    return values


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--courses", nargs="+", default=list(SHIPPED), choices=list(COURSES))
    parser.add_argument("--fixed", nargs="*", type=_mixture, default=[_mixture(m) for m in FIXED],
                        help="fixed mixtures through the mixer, e.g. 0.25,0,0.75")
    parser.add_argument("--warmup", type=float, default=30.0, help="sim s before a fixed policy's window")
    parser.add_argument("--window", type=float, default=100.0, help="sim s measured")
    parser.add_argument("--learn-seconds", type=float, default=1000.0, help="sim s of the learning run")
    parser.add_argument("--seed", type=int, default=0, help="the mixer's seed in every run")
    parser.add_argument("--real-time-factor", type=float, default=5.0)
    parser.add_argument("--domain-id", type=int, default=96)
    parser.add_argument("--logs", type=Path, default=Path("build/robot_learning_ros_logs"))
    add_output_arguments(parser)
    args = parser.parse_args()
    if printed_markdown(args, learning_ros_lines):
        return 0
    if args.learn_seconds <= args.window:
        parser.error("--learn-seconds must be longer than --window")
    data: dict[str, Any] = {"command": " ".join(["bench/robot_learning_ros.py", *sys.argv[1:]]),
                            "warmup": args.warmup, "window": args.window, "learn_seconds": args.learn_seconds,
                            "real_time_factor": args.real_time_factor, "seed": args.seed, "courses": {}}
    seed = ["-p", f"seed:={args.seed}"]
    for course in args.courses:
        config = SHIPPED[course]
        logs = args.logs / course
        one_hot = [[float(i == j) for j in range(len(FOLLOWERS))] for i in range(len(FOLLOWERS))]
        runs: list[tuple[str, list[str] | None, str | None, list[float]]] = [
            (f"{name} alone", None, name, one_hot[i]) for i, name in enumerate(FOLLOWERS)]
        runs += [(f"fixed {tuple(m)}", ["-p", "algorithm:=fixed", "-p", f"fixed_probabilities:={m}", *seed], None, m)
                 for m in args.fixed]
        result: dict[str, Any] = {"config": config, "runs": {}}
        for label, mixer_args, follower, mixture in tqdm(runs, desc=f"{course}: fixed policies", unit="run"):
            tracking = run_graph(course, follower, mixer_args, args.domain_id, logs / label.replace(" ", "_"),
                                 args.warmup, args.window, args.real_time_factor, config)
            # the twin over the same stretch (a follower alone: its one-hot mixture, which forwards it as is)
            result["runs"][label] = {**asdict(tracking), "mixture": mixture,
                                     "twin": twin_window(course, mixture, args.warmup, args.window, args.seed)}
            write_results(args.json, {**data, "courses": {**data["courses"], course: result}})
        checkpoint = (logs / "learned" / "mixer_checkpoint.json").resolve()
        checkpoint.unlink(missing_ok=True)  # this bench's own file: a restart must not resume an old race
        print(f"{course}: learning for {args.learn_seconds:.0f} sim s at {args.real_time_factor}x real time",
              file=sys.stderr)
        tracking = run_graph(course, None, [*seed, "-p", f"checkpoint_path:={checkpoint}"], args.domain_id,
                             logs / "learned", args.learn_seconds - args.window, args.window, args.real_time_factor,
                             config)
        result["learned"] = {**asdict(tracking), "mixture": learned_from_checkpoint(course, checkpoint)}
        result["verdicts"] = verdicts(result)
        data["courses"][course] = result
        write_results(args.json, data)
    print("\n".join(learning_ros_lines(data)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
