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
import json
import sys
import time
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.envs.course_file import CourseFileError, load_course_file  # noqa: E402
from improper_ros.envs.courses import COURSES  # noqa: E402
from improper_ros.experiments.generality.learner_specs import parse_spec  # noqa: E402
from improper_ros.experiments.generality.suite import run_suite  # noqa: E402
from improper_ros.experiments.generality.tasks import robot_task_on_file, select_tasks  # noqa: E402
from improper_ros.experiments.robot.verdicts import robot_verdicts  # noqa: E402
from improper_ros.experiments.trials.arguments import add_engine_arguments  # noqa: E402
from improper_ros.experiments.trials.engine import Engine  # noqa: E402

SHIPPED = "robot=config:config/robot_demo.yaml"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--courses", nargs="+", default=list(COURSES), choices=list(COURSES))
    parser.add_argument("--course-file", type=Path, default=None,
                        help="a YAML or CSV of x, y waypoints to run instead of --courses (envs/course_file.py)")
    parser.add_argument("--learner", action="append", default=None, metavar="SPEC",
                        help=f"the learner(s) under test (default {SHIPPED}); forms: experiments/generality/"
                             "learner_specs.py")
    parser.add_argument("--scale", type=float, default=1.0, help="scale the budget and window caps (< 1: a quick look)")
    parser.add_argument("--cache", type=Path, default=Path("build/.trials"))
    parser.add_argument("--json", type=Path, required=True)
    add_engine_arguments(parser)
    args = parser.parse_args()
    try:
        learners = [parse_spec(text) for text in (args.learner or [SHIPPED])]
    except ValueError as error:
        parser.error(str(error))
    if args.seeds < 2:
        parser.error("--seeds: at least 2 (the best fixed mixture is picked on the other seeds)")
    tasks = select_tasks([f"robot_{course}" for course in args.courses])
    if args.course_file is not None:
        try:
            tasks = [robot_task_on_file(load_course_file(args.course_file).name, str(args.course_file))]
        except CourseFileError as error:
            print(f"error: --course-file: {error}", file=sys.stderr)
            return 2
    began = time.perf_counter()
    with Engine(args.workers, args.scheduler, None if args.no_cache else args.cache, desc="robot") as engine:
        results = run_suite(tasks, learners, args.seeds, engine, scale=args.scale)
        where = engine.where
    courses = {}
    for task in tasks:
        result = results[task.name]
        courses[task.params["course"]] = {**result, "verdicts": robot_verdicts(result["summary"])}
    out = {"command": " ".join(["bench/robot_mixture.py", *sys.argv[1:]]), "seeds": args.seeds, "scale": args.scale,
           "learners": [spec.as_dict() for spec in learners], "where": where,
           "seconds": time.perf_counter() - began, "courses": courses}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(out, indent=1))
    for course, result in courses.items():
        for label, v in result["verdicts"].items():
            print(f"{course} {label}: end/best fixed {v['over_best_fixed']:.3f} "
                  f"(start {v['start_over_best_fixed']:.3f}), "
                  f"end/best alone {v['over_best_alone']:.3f}, {'meets' if v['meets'] else 'misses'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
