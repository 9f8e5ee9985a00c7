"""The generality suite: the package's learners (and PPO) against the best fixed mixture, task by task.

    .venv/bin/python bench/generality.py --seeds 10 --json build/generality.json
    .venv/bin/python bench/generality.py --seeds 10 --ppo --learner ctx=nac:policy_features=bias_state \
        --json build/ppo.json

Tasks, base-policy rules, judges and starts: improper_ros/experiments/generality/tasks.py; the
scoring rules (out-of-sample best fixed mixture, the normalised scale, start beside end):
improper_ros/experiments/generality/scoring.py. The package's default learner always runs; each
--learner adds one (see experiments/generality/learner_specs.py for the forms); --ppo adds
stable-baselines3 PPO over the same base policies (the bench extra: make setup-bench). The trials
run on the trial engine (--workers, --scheduler), cached in --cache, so a second run with more
learners or PPO reuses what the first computed. BENCHMARKS.md renders the JSON (`make bench`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.experiments.benchmarks.results_file import write_results  # noqa: E402
from improper_ros.experiments.generality.arguments import (  # noqa: E402
    add_suite_arguments,
    check_suite_arguments,
    run_suite_from_args,
)
from improper_ros.experiments.generality.learner_specs import DEFAULT, parse_spec  # noqa: E402
from improper_ros.experiments.generality.tasks import TASKS, select_tasks  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=None, metavar="TASK", help=f"some of {', '.join(TASKS)}")
    parser.add_argument("--learner", action="append", default=[], metavar="SPEC",
                        help="another learner: nac, spge:spge_learning_rate=0.05, config:FILE.yaml, LABEL=SPEC")
    parser.add_argument("--ppo", action="store_true", help="PPO over the same base policies (the bench extra)")
    add_suite_arguments(parser)
    args = parser.parse_args()
    try:
        tasks = select_tasks(args.tasks)
        learners = [parse_spec(DEFAULT)] + [parse_spec(text) for text in args.learner]
    except ValueError as error:
        parser.error(str(error))
    check_suite_arguments(parser, args, learners)
    results, where, seconds = run_suite_from_args(args, tasks, learners, "generality", with_ppo=args.ppo)
    out = {"command": " ".join(["bench/generality.py", *sys.argv[1:]]), "seeds": args.seeds, "scale": args.scale,
           "learners": [spec.as_dict() for spec in learners], "ppo": args.ppo, "where": where,
           "seconds": seconds, "tasks": results}
    write_results(args.json, out)
    for name, task in results.items():
        scores = ", ".join(f"{label} {row['start']:.2f} -> {row['final']:.2f}"
                           for label, row in task["summary"]["learners"].items())
        print(f"{name}: {scores}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
