"""`improper-ros learn BAG... --out CHECKPOINT`: a mixture learned from recorded runs (api/learn_from_bags.py).

Exit 0 with the checkpoint (and the report folder, with --report) written; exit 2 and one line on
stderr, nothing written, when the bags cannot vouch for a mixture or an argument is wrong.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from improper_ros.api.learn_from_bags import MIN_ESS, LearnRefused, learn_from_bags
from improper_ros.evaluate.strict_json import dumps
from improper_ros.evaluate.window_estimator import DEFAULT_BOOTSTRAP, DEFAULT_HORIZON, DEFAULT_LEVEL


def register(subparsers: Any) -> None:
    """Add the ``learn`` subcommand."""
    parser = subparsers.add_parser("learn", help="learn a fixed mixture from bags, off-policy, into a checkpoint")
    parser.add_argument("bags", nargs="+", metavar="BAG", help="bag folders (or single .mcap / .db3 files)")
    parser.add_argument("--out", required=True, help="the checkpoint to write (mixer algorithm: fixed)")
    parser.add_argument("--report", default=None, help="folder for report.md, report.json and candidates.png")
    parser.add_argument("--horizon", type=int, default=DEFAULT_HORIZON,
                        help="K, decisions in each importance weight (a few times the system's memory, in ticks)")
    parser.add_argument("--grid-step", type=float, default=None,
                        help="candidates: every mixture whose entries are multiples of this (default by controllers)")
    parser.add_argument("--candidate", action="append", nargs="+", type=float, metavar="P",
                        help="score this mixture (one probability per controller) instead of the grid; repeat")
    parser.add_argument("--min-ess", type=float, default=MIN_ESS,
                        help="effective sample size (in windows) below which a candidate is not vouched for")
    parser.add_argument("--level", type=float, default=DEFAULT_LEVEL, help="confidence level of the intervals")
    parser.add_argument("--bootstrap", type=int, default=DEFAULT_BOOTSTRAP, help="bootstrap resamples per candidate")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstrap and of the checkpoint's sampler")
    parser.add_argument("--namespace", default=None, help="namespace of the mixer topics")
    parser.add_argument("--logging-mixture", nargs="+", type=float, metavar="P", default=None,
                        help="the fixed mixture runs without mixer/probabilities were recorded under")
    parser.add_argument("--json", action="store_true", help="print the result (report.json's content) to stdout")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        learned = learn_from_bags(
            args.bags, args.out, report=args.report, horizon=args.horizon, grid_step=args.grid_step,
            candidates=args.candidate, min_ess=args.min_ess, level=args.level, bootstrap=args.bootstrap,
            seed=args.seed, namespace=args.namespace, logging_mixture=args.logging_mixture, progress=not args.json,
        )
    except LearnRefused as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    chosen = learned.result["chosen"]
    if args.json:
        print(dumps(learned.result, indent=2))
    else:
        low, high = chosen["interval"]
        print(f"learned mixture {' '.join(f'{p:.3f}' for p in learned.probabilities)} "
              f"({', '.join(learned.controllers)}): estimated value {chosen['value']:.6g} [{low:.6g}, {high:.6g}], "
              f"ESS {chosen['ess']:.1f}; checkpoint {learned.checkpoint}"
              + (f", report {learned.report}" if learned.report else ""))
    return 0
