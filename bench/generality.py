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
import json
import sys
import time
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.experiments.generality.learner_specs import DEFAULT, parse_spec  # noqa: E402
from improper_ros.experiments.generality.suite import run_suite  # noqa: E402
from improper_ros.experiments.generality.tasks import TASKS, select_tasks  # noqa: E402
from improper_ros.experiments.trials.arguments import add_engine_arguments  # noqa: E402
from improper_ros.experiments.trials.engine import Engine  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--tasks", nargs="+", default=None, metavar="TASK", help=f"some of {', '.join(TASKS)}")
    parser.add_argument("--learner", action="append", default=[], metavar="SPEC",
                        help="another learner: nac, spge:spge_learning_rate=0.05, config:FILE.yaml, LABEL=SPEC")
    parser.add_argument("--ppo", action="store_true", help="PPO over the same base policies (the bench extra)")
    parser.add_argument("--scale", type=float, default=1.0, help="scale budgets and judge windows (< 1: a quick look)")
    parser.add_argument("--cache", type=Path, default=Path("build/.trials"))
    parser.add_argument("--json", type=Path, required=True)
    add_engine_arguments(parser)
    args = parser.parse_args()
    try:
        tasks = select_tasks(args.tasks)
        learners = [parse_spec(DEFAULT)] + [parse_spec(text) for text in args.learner]
    except ValueError as error:
        parser.error(str(error))
    if args.seeds < 2:
        parser.error("--seeds: at least 2 (the best fixed mixture is picked on the other seeds)")
    if len({spec.label for spec in learners}) < len(learners):
        parser.error("two learners share a label: name one with LABEL=SPEC")
    began = time.perf_counter()
    with Engine(args.workers, args.scheduler, None if args.no_cache else args.cache, desc="generality") as engine:
        results = run_suite(tasks, learners, args.seeds, engine, with_ppo=args.ppo, scale=args.scale)
        where = engine.where
    out = {"command": " ".join(["bench/generality.py", *sys.argv[1:]]), "seeds": args.seeds, "scale": args.scale,
           "learners": [spec.as_dict() for spec in learners], "ppo": args.ppo, "where": where,
           "seconds": time.perf_counter() - began, "tasks": results}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(out, indent=1))
    for name, task in results.items():
        scores = ", ".join(f"{label} {row['start']:.2f} -> {row['final']:.2f}"
                           for label, row in task["summary"]["learners"].items())
        print(f"{name}: {scores}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
