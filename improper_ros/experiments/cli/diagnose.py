"""`improper-ros diagnose gradient`: does a learner's update point where the task's metric improves?

    improper-ros diagnose gradient --task robot:chicane --mixture uniform --seeds 0,1 --json
    improper-ros diagnose gradient --task queues:0.4,0.4 --learner nac --mixture 0.8,0.2

Runs evaluate.gradient_check.diagnose_gradient: the learner's mean update with theta frozen at the
mixture, the finite-difference gradient of the mean reward there (common random numbers per seed),
and their cosine per seed with its standard error. Tasks:

- robot:<course>: the in-process twin of the robot graph, with the followers of the course's shipped
  configuration (experiments/robot/twin.py); the learner is that configuration's unless --learner
  or --settings names another;
- queues:<rate>,<rate>: the two-queue system under {serve:0, serve:1} (buffer 1000), continuing.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from typing import Any

import numpy as np
from tqdm import tqdm


def register(subparsers: Any) -> None:
    diagnose = subparsers.add_parser("diagnose", help="diagnostics of a learner on a task")
    tools = diagnose.add_subparsers(dest="diagnosis", required=True)
    gradient = tools.add_parser("gradient", help="the learner's mean update at a frozen mixture against the "
                                "finite-difference direction of the metric, and their cosine")
    gradient.add_argument("--task", required=True, help="robot:<course> or queues:<rate>,<rate>")
    gradient.add_argument("--learner", default=None, help="an algorithm name (default: the task's learner)")
    gradient.add_argument("--settings", default=None, help="learner settings as a JSON object (algorithm included)")
    gradient.add_argument("--mixture", default="uniform", help="'uniform' or probabilities, e.g. 0.8,0.2")
    gradient.add_argument("--seeds", default="0,1", help="comma-separated seeds (default 0,1)")
    gradient.add_argument("--ticks", type=int, default=20_000, help="steps of the frozen learner per seed")
    gradient.add_argument("--fd-step", type=float, default=0.5, help="h of the central differences in theta")
    gradient.add_argument("--fd-ticks", type=int, default=3_600, help="steps of each fixed-mixture run")
    gradient.add_argument("--warmup", type=int, default=600, help="steps of each run the metric leaves out")
    gradient.add_argument("--json", action="store_true", help="print the result as JSON")
    gradient.set_defaults(func=run_gradient)


def task_of(spec: str) -> tuple[Callable[[int], Any], int, dict[str, Any]]:
    """(env factory, number of controllers, default learner settings) of a --task; ValueError if unknown."""
    kind, _, argument = spec.partition(":")
    if kind == "robot":
        from improper_ros.experiments.robot.twin import followers_of, learner_settings_of, shipped_config, twin

        config = shipped_config(argument)
        specs = followers_of(config)
        return twin(argument, specs), len(specs), learner_settings_of(config)
    if kind == "queues":
        from improper_ros.envs.controlled import QueueEnv
        from improper_ros.envs.queues import QueueNetworkConfig

        try:
            rates = tuple(float(r) for r in argument.split(","))
        except ValueError:
            rates = ()
        if len(rates) != 2 or not all(0.0 <= r <= 1.0 for r in rates):
            raise ValueError(f"queues needs two arrival rates in [0, 1], e.g. queues:0.4,0.4; got {argument!r}")
        network = QueueNetworkConfig(rates=rates)
        return lambda seed: QueueEnv(network, ["serve:0", "serve:1"], seed), 2, {"algorithm": "nac"}
    raise ValueError(f"unknown task {spec!r}: expected robot:<course> or queues:<rate>,<rate>")


def _mixture(text: str, count: int) -> list[float]:
    if text == "uniform":
        return [1.0 / count] * count
    values = [float(v) for v in text.split(",")]
    if len(values) != count:
        raise ValueError(f"--mixture needs {count} probabilities, got {len(values)}")
    return values


def run_gradient(args: argparse.Namespace) -> int:
    from improper_ros.evaluate.gradient_check import diagnose_gradient

    try:
        make_env, count, settings = task_of(args.task)
        if args.settings:
            settings = json.loads(args.settings)
            if not isinstance(settings, dict):
                raise ValueError("--settings must be a JSON object")
        elif args.learner:
            settings = {"algorithm": args.learner}
        mixture = _mixture(args.mixture, count)
        seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
        total = len(seeds) * (args.ticks + 2 * count * args.fd_ticks)
        with tqdm(total=total, desc="gradient check", unit="step", disable=args.json) as bar:
            result = diagnose_gradient(settings, make_env, mixture, seeds=seeds, ticks=args.ticks,
                                       fd_step=args.fd_step, fd_ticks=args.fd_ticks, warmup=args.warmup,
                                       progress=bar.update)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    summary = {"task": args.task, "learner": settings, **result.as_dict()}
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"learner {settings} at {np.round(mixture, 3).tolist()} on {args.task}, seeds {seeds}")
    print(f"mean update (centred):        {np.round(summary['update'], 4).tolist()} "
          f"+- {np.round(summary['update_se'], 4).tolist()}")
    print(f"finite differences (centred): {np.round(summary['finite_difference'], 4).tolist()} "
          f"+- {np.round(summary['finite_difference_se'], 4).tolist()}")
    se = "" if summary["cosine_se"] is None else f" +- {summary['cosine_se']:.2f}"
    print(f"cosine per seed {np.round(summary['cosines'], 2).tolist()}: mean {summary['cosine_mean']:.2f}{se}; "
          f"of the means {summary['cosine_of_means']:.2f}")
    return 0
