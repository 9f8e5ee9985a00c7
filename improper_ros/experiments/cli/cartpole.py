"""`improper-ros experiment cartpole`: the paper's cartpole table and corner scenario.

register() takes the *experiment* subparsers (improper_ros.experiments.cli.experiment adds
them), so the command is `improper-ros experiment cartpole --table ...`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

from improper_ros.experiments.paper.cartpole_config import LEARNERS, CartpoleExperimentConfig
from improper_ros.experiments.paper.cartpole_operating_points import OPERATING_POINTS
from improper_ros.policies.lqr import PERTURBATIONS

STDOUT = Path("-")


def register(experiment_subparsers: argparse._SubParsersAction) -> None:
    """Add the `cartpole` subcommand to `improper-ros experiment`."""
    defaults = CartpoleExperimentConfig()
    parser = experiment_subparsers.add_parser(
        "cartpole",
        help="cartpole table: K_opt +/- Delta, their learned mixture, K_opt",
        description=(
            "Reproduce the paper's cartpole table: mean steps upright (capped) and falls "
            "for K1 = K_opt + Delta, K2 = K_opt - Delta, the mixture learned online from "
            "pi(K1) = 0.9, and K_opt; --corner runs {K_opt, K_opt + Delta} from "
            "pi(K_opt) = 0.2. --delta paper (default) is the paper's absolute Delta at the seed "
            "and std its rule picks (experiments/paper/cartpole_operating_points.py); --delta harsh "
            "is the relative Delta (scale 0.7, seed 11) that the table used first."
        ),
    )
    parser.add_argument("--table", action="store_true", help="run the table (default)")
    parser.add_argument("--corner", action="store_true", help="run the corner scenario")
    parser.add_argument("--trials", type=int, default=defaults.trials,
                        help="initial states per row (default %(default)s)")
    parser.add_argument("--max-steps", type=int, default=defaults.max_steps,
                        help="episode cap (default %(default)s)")
    parser.add_argument("--learner", choices=LEARNERS, default=defaults.learner,
                        help="spge (fast settings), spge-paper, nac or ac (default %(default)s)")
    parser.add_argument("--learning-steps", type=int, default=defaults.learning_steps,
                        help="online simulator steps for learning (default %(default)s)")
    parser.add_argument("--corner-learning-steps", type=int, default=defaults.corner_learning_steps,
                        help="online simulator steps for the corner scenario (default %(default)s)")
    parser.add_argument("--delta", choices=tuple(OPERATING_POINTS), default="paper",
                        help="operating point: Delta and SPGE rollout length (default %(default)s)")
    parser.add_argument("--search-delta", action="store_true",
                        help="rerun the rule that picks the paper point's seed and std (batched dynamics, "
                             "about half a minute) and use its pick; the search goes into the JSON")
    parser.add_argument("--perturbation", choices=PERTURBATIONS, default=None,
                        help="override: absolute Delta_i = s N(0,1) or relative s |K_i| N(0,1)")
    parser.add_argument("--perturbation-scale", type=float, default=None,
                        help="override: s of Delta (the std when absolute)")
    parser.add_argument("--perturbation-seed", type=int, default=None,
                        help="override: seed of the one Delta used by the table")
    parser.add_argument("--spge-rollout-length", type=int, default=None,
                        help="override: lt of the spge learner's rollouts")
    parser.add_argument("--urdf", default=defaults.urdf,
                        help="gym (l=0.5 m), paper (l=1 m) or a URDF path (default %(default)s)")
    parser.add_argument("--seed", type=int, default=defaults.seed, help="learning/sampling seed")
    parser.add_argument("--json", type=Path, nargs="?", const=STDOUT,
                        help="write the result as JSON to this file; without a file, to stdout (the text "
                             "table then goes to stderr)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from improper_ros.experiments.paper.cartpole_table import format_table, run_corner, run_table

    overrides = {name: getattr(args, name) for name in
                 ("perturbation", "perturbation_scale", "perturbation_seed", "spge_rollout_length")
                 if getattr(args, name) is not None}
    try:
        config = CartpoleExperimentConfig.at(
            args.delta,
            urdf=args.urdf,
            trials=args.trials,
            max_steps=args.max_steps,
            learner=args.learner,
            learning_steps=args.learning_steps,
            corner_learning_steps=args.corner_learning_steps,
            seed=args.seed,
            **overrides,
        )
        config.validate()
    except ValueError as error:
        print(f"improper-ros experiment cartpole: {error}", file=sys.stderr)
        return 2
    progress = not args.quiet
    text = sys.stderr if args.json == STDOUT else sys.stdout
    output: dict = {}
    search = None
    if args.search_delta:
        from improper_ros.experiments.paper.delta_rule import search_delta

        search = search_delta(config.urdf, config.max_steps, progress)
        if search["pick"] is None:
            print("improper-ros experiment cartpole: the delta rule found no seed on its std ladder",
                  file=sys.stderr)
            return 1
        pick = search["pick"]
        config = dataclasses.replace(config, perturbation=pick["perturbation"], perturbation_scale=pick["scale"],
                                     perturbation_seed=pick["seed"])
        print(f"delta rule: std {pick['scale']:g}, seed {pick['seed']} "
              f"(K1 {search['falls']['K1']}, K2 {search['falls']['K2']} falls on the batched dynamics)", file=text)
    if args.table or not args.corner:
        output = run_table(config, progress=progress)
        print(format_table(output), file=text)
    if args.corner:
        corner = run_corner(config, progress=progress)
        print(
            f"corner {{K_opt, K_opt + Delta}} from pi(K_opt) = 0.2: "
            f"pi(K_opt) = {corner['probabilities'][0]:.3f} "
            f"({'ok' if corner['success'] else 'FAILED'}: target >= 0.9)", file=text,
        )
        output = {**output, "corner": corner} if output else corner
    if search is not None:
        output["delta_search"] = search
    if args.json == STDOUT:
        print(json.dumps(output, indent=2))
    elif args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(output, indent=2) + "\n")
    return 0


def register_demo(demo_subparsers: argparse._SubParsersAction) -> None:
    """Add `cartpole` to `improper-ros demo` (demo_cli calls this when it exists)."""
    from improper_ros.experiments.demos.cartpole_demo import CartpoleDemoConfig

    defaults = CartpoleDemoConfig()
    parser = demo_subparsers.add_parser(
        "cartpole",
        help="cartpole_sim, lqr_controllers K_opt +/- Delta and the SPGE mixer as ROS processes",
        description=(
            "Run cartpole_sim, two lqr_controllers (K1 = K_opt + Delta, K2 = K_opt - Delta, the "
            "harsh table's Delta: `experiment cartpole --delta harsh`) and the mixer learning online "
            "with SPGE from pi(K1) = 0.9, record a bag, "
            "write runs/<timestamp>/report.md with plots, and compare the learned mixture with the "
            "in-process twin of the same graph (same seed and settings)."
        ),
    )
    parser.add_argument("--steps", type=int, default=defaults.steps,
                        help="simulator steps in total (default %(default)s)")
    parser.add_argument("--seed", type=int, default=defaults.seed)
    parser.add_argument("--episode-steps", type=int, default=defaults.episode_steps,
                        help="the sim's episode cap; the default is SPGE's rollout length + 1, "
                             "so rollouts and episodes end together (default %(default)s)")
    parser.add_argument("--trials", type=int, default=defaults.trials,
                        help="in-process evaluation trials of the learned mixture; 0 skips (default %(default)s)")
    parser.add_argument("--runs", type=Path, default=Path("runs"), help="folder for runs/<timestamp>/")
    parser.add_argument("--domain-id", type=int, default=None,
                        help="ROS_DOMAIN_ID for the demo's graph (default: derived from the pid, 100-199)")
    parser.add_argument("--storage", choices=("mcap", "sqlite3"), default=defaults.storage)
    parser.add_argument("--timeout", type=float, default=None, help="give up after this many seconds")
    parser.add_argument("--executor", choices=("single", "events"), default=defaults.executor,
                        help="the mixer's rclpy executor (default %(default)s)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.set_defaults(func=run_cartpole)


def run_cartpole(args: argparse.Namespace) -> int:
    from improper_ros.experiments.cli.demo_runner import run_demo
    from improper_ros.experiments.demos.cartpole_demo import CartpoleDemoConfig, run_cartpole_demo

    config = CartpoleDemoConfig(steps=args.steps, seed=args.seed, episode_steps=args.episode_steps,
                                trials=args.trials, storage=args.storage, executor=args.executor)
    try:
        config.validate()
    except ValueError as error:
        print(f"improper-ros demo cartpole: {error}", file=sys.stderr)
        return 2

    def lines(summary: dict[str, Any]) -> list[str]:
        result = summary["cartpole"]
        ros, twin = result["ros"]["final_mixture"], result["twin"]["final_mixture"]
        found = [f"run: {summary['run_dir']}  ({result['ros_seconds']:.0f} s through ROS)",
                 f"final pi (K1, K2): ROS ({ros[0]:.3f}, {ros[1]:.3f})  in-process twin ({twin[0]:.3f}, "
                 f"{twin[1]:.3f})  max difference {result['max_probability_difference']:.3f}",
                 f"episodes: ROS {result['ros']['episodes']} ({result['ros']['falls']} falls), "
                 f"twin {result['twin']['episodes']} ({result['twin']['falls']} falls)"]
        evaluation = result.get("evaluation")
        if evaluation:
            row = evaluation["ros"]
            found.append(f"learned mixture through ROS, frozen, {row['trials']} trials: {row['mean_steps']:.1f} mean "
                         f"steps upright, {row['falls']} falls (table: <= {evaluation['table_learned_falls_at_most']})")
        return [*found, f"report: {summary['run_dir']}/report.md"]

    return run_demo(args, lambda domain: run_cartpole_demo(config, args.runs, domain, timeout=args.timeout), lines)
