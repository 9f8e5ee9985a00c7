"""`improper-ros experiment paper`: regenerate Sec. 5 and the appendix into --out DIR.

register() takes the *experiment* subparsers, like cartpole_cli.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from improper_ros.experiments.paper.cases import CASES, SIZES
from improper_ros.experiments.trials.arguments import add_engine_arguments


def register(experiment_subparsers: argparse._SubParsersAction) -> None:
    parser = experiment_subparsers.add_parser(
        "paper", help="all of the paper's experiments: plots, c_t, tables, report.md",
        description="Run every case (both variants + baselines) and the two tables; write DIR/report.md, "
                    "DIR/summary.json and one PNG per case.",
    )
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    sizes = parser.add_mutually_exclusive_group()
    sizes.add_argument("--quick", action="store_const", const="quick", dest="size", help="< 10 min on 2 cores")
    sizes.add_argument("--tiny", action="store_const", const="tiny", dest="size", help="seconds; for CI")
    sizes.add_argument("--full", action="store_const", const="full", dest="size", help="the paper's 20 trials")
    parser.add_argument("--cases", nargs="+", default=None, choices=[c.name for c in CASES],
                        help="only these cases")
    parser.add_argument("--no-tables", action="store_true", help="skip the delay and falls tables")
    parser.add_argument("--seed", type=int, default=0, help="trial k of every case runs with seed SEED + k")
    parser.add_argument("--trials", type=int, default=None,
                        help="default-variant trials per case (default: the size's)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_engine_arguments(parser)
    parser.set_defaults(func=run, size="full")
    assert set(SIZES) >= {"tiny", "quick", "full"}


def run(args: argparse.Namespace) -> int:
    from improper_ros.experiments.paper.pipeline import run_paper

    summary = run_paper(args.out, args.size, args.cases, tables=not args.no_tables, progress=not args.quiet,
                        seed=args.seed, trials=args.trials, workers=args.workers, scheduler=args.scheduler,
                        cache=not args.no_cache)
    engine = summary["engine"]
    print(f"wrote {args.out / 'report.md'} ({summary['seconds']:.0f} s on {engine['where']}; "
          f"{engine['ran']} tasks run, {engine['cached']} from the cache)")
    return 0


def main(argv: list[str] | None = None) -> int:
    """`python -m improper_ros.experiments.cli.paper --out DIR --quick` (before the experiment CLI wires it)."""
    parser = argparse.ArgumentParser(prog="improper-ros experiment")
    register(parser.add_subparsers(dest="experiment", required=True))
    args = parser.parse_args(["paper", *(sys.argv[1:] if argv is None else argv)])
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
