"""`improper-ros experiment ...`: in-process reproductions (no ROS), with progress bars."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from tqdm import tqdm

from improper_ros.core.acil_addons import ADDON_NAMES
from improper_ros.core.learners import LEARNER_ALGORITHMS
from improper_ros.evaluate.convergence import TOLERANCE


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("experiment", help="in-process experiments of the paper")
    experiments = parser.add_subparsers(dest="experiment", required=True)
    queue = experiments.add_parser("queue", help="queue network with base schedulers, mixed by a learner")
    queue.add_argument("--rates", type=float, nargs="+", default=[0.4, 0.4])
    queue.add_argument("--controllers", nargs="+", default=["serve:0", "serve:1"],
                       help="serve:<q>[+<q>], lqf, max_weight, mer")
    queue.add_argument("--network", default="two_queue", help="two_queue or path4")
    queue.add_argument("--algorithm", choices=LEARNER_ALGORITHMS, default="nac")
    queue.add_argument("--variant", choices=("robust", "paper"), default="robust",
                       help="every learner setting not given here takes this variant's value")
    queue.add_argument("--robust-addons", nargs="*", default=None, metavar="ADDON",
                       help=f"add-ons on top of the variant, some of {', '.join(ADDON_NAMES)} (none: no add-ons)")
    queue.add_argument("--features", default=None, help="critic features (default: the variant's)")
    queue.add_argument("--steps", type=int, default=20_000)
    queue.add_argument("--seeds", type=int, default=10)
    queue.add_argument("--theta-init", type=float, nargs="+", default=None)
    queue.add_argument("--switch-at", type=int, default=None)
    queue.add_argument("--rates-after", type=float, nargs="+", default=None)
    queue.add_argument("--tie-break", default="random", choices=("random", "max_weight", "first"))
    queue.add_argument("--buffer", type=int, default=1000)
    queue.add_argument("--json", type=Path, default=None, help="write the runs as JSON here")
    queue.add_argument("--plot", type=Path, default=None, help="write a probabilities PNG here")
    queue.set_defaults(func=run_queue_command)
    from improper_ros.experiments.cli.cartpole import register as register_cartpole
    from improper_ros.experiments.cli.paper import register as register_paper

    register_cartpole(experiments)
    register_paper(experiments)


def run_queue_command(args: argparse.Namespace) -> int:
    from improper_ros.experiments.paper.queue_experiment import QueueExperiment, run_experiment

    experiment = QueueExperiment(
        rates=args.rates, controllers=args.controllers, algorithm=args.algorithm, steps=args.steps,
        seeds=args.seeds, network=args.network, buffer=args.buffer, theta_init=args.theta_init,
        switch_at=args.switch_at, rates_after=args.rates_after, tie_break=args.tie_break,
        settings={"variant": args.variant, "robust_addons": args.robust_addons, "features": args.features},
    )
    with tqdm(total=args.steps * args.seeds, desc="queue experiment", unit="tick", unit_scale=True) as bar:
        result = run_experiment(experiment, progress=bar.update)
    for run in result["runs"]:
        probs = ", ".join(f"{p:.3f}" for p in run["final_probabilities"])
        line = f"seed {run['seed']}: pi = [{probs}], mean backlog {run['mean_backlog']:.2f}"
        if "steps_to_band" in run:
            line += (f", steps to enter and hold the {TOLERANCE:g} band of the best fixed mixture: "
                     f"{run['steps_to_band']}")
        print(line)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result))
    if args.plot is not None:
        from improper_ros.experiments.paper.queue_plots import plot_probabilities

        plot_probabilities(result, args.plot)
    return 0
