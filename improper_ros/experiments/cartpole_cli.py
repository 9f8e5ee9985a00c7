"""`improper-ros experiment cartpole`: the paper's cartpole table and corner scenario.

register() takes the *experiment* subparsers (improper_ros.experiments.cli adds
them), so the command is `improper-ros experiment cartpole --table ...`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from improper_ros.experiments.cartpole import (
    LEARNERS,
    CartpoleExperimentConfig,
    format_table,
    run_corner,
    run_table,
)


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
            "pi(K_opt) = 0.2."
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
    parser.add_argument("--perturbation-scale", type=float, default=defaults.perturbation_scale,
                        help="s in Delta_i = s |K_i| N(0,1) (default %(default)s)")
    parser.add_argument("--perturbation-seed", type=int, default=defaults.perturbation_seed,
                        help="seed of the one Delta used by the table (default %(default)s)")
    parser.add_argument("--urdf", default=defaults.urdf,
                        help="gym (l=0.5 m), paper (l=1 m) or a URDF path (default %(default)s)")
    parser.add_argument("--seed", type=int, default=defaults.seed, help="learning/sampling seed")
    parser.add_argument("--json", type=Path, help="write the result as JSON to this file")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    config = CartpoleExperimentConfig(
        urdf=args.urdf,
        perturbation_scale=args.perturbation_scale,
        perturbation_seed=args.perturbation_seed,
        trials=args.trials,
        max_steps=args.max_steps,
        learner=args.learner,
        learning_steps=args.learning_steps,
        seed=args.seed,
    )
    try:
        config.validate()
    except ValueError as error:
        print(f"improper-ros experiment cartpole: {error}", file=sys.stderr)
        return 2
    progress = not args.quiet
    output: dict = {}
    if args.table or not args.corner:
        output = run_table(config, progress=progress)
        print(format_table(output))
    if args.corner:
        corner = run_corner(config, progress=progress)
        print(
            f"corner {{K_opt, K_opt + Delta}} from pi(K_opt) = 0.2: "
            f"pi(K_opt) = {corner['probabilities'][0]:.3f} "
            f"({'ok' if corner['success'] else 'FAILED'}: target >= 0.9)"
        )
        output = {**output, "corner": corner} if output else corner
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(output, indent=2) + "\n")
    return 0
