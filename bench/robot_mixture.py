"""The robot's policies on both courses, in process (the twin of the ROS graph), judged in steady state.

    .venv/bin/python bench/robot_mixture.py --seeds 10 --json build/robot.json

Per course (tasks robot_<course> of experiments/generality/tasks.py): the rule of
experiments/robot/follower_rule.py picks the three followers; each follower alone, the uniform
mixture and every mixture of a 0.25 simplex grid are judged over whole laps after a warm-up lap on
each seed; the learner under test (--learner; default: the mixer section of
config/robot_demo.yaml, the shipped robot configuration) learns for 20,000 ticks (1,000 sim s)
from uniform on each seed and is judged at its start, at checkpoints and at its end. The best
fixed mixture and the best follower alone are picked on the other seeds than the one they are
scored on. Reported per course: every policy's medians, the learner's start and end, and the
issue's ratios (experiments/robot/verdicts.py). Runs on the trial engine (--workers, --scheduler)
with its cache (--cache): `bench/generality.py` reuses the fixed mixtures judged here.
`--course-file my_track.yaml` runs a course of one's own instead (envs/course_file.py), named by the file.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.envs.course_file import CourseFileError, load_course_file  # noqa: E402
from improper_ros.envs.courses import COURSES  # noqa: E402
from improper_ros.experiments.benchmarks.results_file import write_results  # noqa: E402
from improper_ros.experiments.generality.arguments import (  # noqa: E402
    add_suite_arguments,
    check_suite_arguments,
    run_suite_from_args,
)
from improper_ros.experiments.generality.learner_specs import parse_spec  # noqa: E402
from improper_ros.experiments.generality.tasks import robot_task_on_file, select_tasks  # noqa: E402
from improper_ros.experiments.robot.verdicts import robot_verdicts  # noqa: E402

SHIPPED = "robot=config:config/robot_demo.yaml"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--courses", nargs="+", default=list(COURSES), choices=list(COURSES))
    parser.add_argument("--course-file", type=Path, default=None,
                        help="a YAML or CSV of x, y waypoints to run instead of --courses (envs/course_file.py)")
    parser.add_argument("--learner", action="append", default=None, metavar="SPEC",
                        help=f"the learner(s) under test (default {SHIPPED}); forms: experiments/generality/"
                             "learner_specs.py")
    add_suite_arguments(parser)
    args = parser.parse_args()
    try:
        learners = [parse_spec(text) for text in (args.learner or [SHIPPED])]
    except ValueError as error:
        parser.error(str(error))
    check_suite_arguments(parser, args, learners)
    tasks = select_tasks([f"robot_{course}" for course in args.courses])
    if args.course_file is not None:
        try:
            tasks = [robot_task_on_file(load_course_file(args.course_file).name, str(args.course_file))]
        except CourseFileError as error:
            print(f"error: --course-file: {error}", file=sys.stderr)
            return 2
    results, where, seconds = run_suite_from_args(args, tasks, learners, "robot")
    courses = {}
    for task in tasks:
        result = results[task.name]
        courses[task.params["course"]] = {**result, "verdicts": robot_verdicts(result["summary"])}
    out = {"command": " ".join(["bench/robot_mixture.py", *sys.argv[1:]]), "seeds": args.seeds, "scale": args.scale,
           "learners": [spec.as_dict() for spec in learners], "where": where,
           "seconds": seconds, "courses": courses}
    write_results(args.json, out)
    for course, result in courses.items():
        for label, v in result["verdicts"].items():
            print(f"{course} {label}: end/best fixed {v['over_best_fixed']:.3f} "
                  f"(start {v['start_over_best_fixed']:.3f}), "
                  f"end/best alone {v['over_best_alone']:.3f}, {'meets' if v['meets'] else 'misses'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
