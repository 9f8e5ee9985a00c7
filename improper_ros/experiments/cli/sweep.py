"""`improper-ros sweep GRID.yaml`: a user's grid of learner settings x seeds x cases on the trial engine."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from improper_ros.experiments.trials.arguments import add_engine_arguments


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "sweep", help="a grid of learner settings x seeds x paper cases, on local workers or a Dask cluster",
        description="Run every cell of GRID.yaml (keys: cases, algorithms, variant, steps, seeds, settings; "
                    "see improper_ros/experiments/paper/sweep.py) over its seeds; print a table, write --json.")
    parser.add_argument("grid", type=Path, help="the grid, a YAML file")
    parser.add_argument("--json", type=Path, default=None, help="write the cells here")
    parser.add_argument("--cache", type=Path, default=None,
                        help="keep finished trials in this folder, so a restarted sweep runs only what is missing")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_engine_arguments(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import yaml

    from improper_ros.experiments.paper.sweep import SweepError, run_sweep, table_lines

    try:
        grid = yaml.safe_load(args.grid.read_text(encoding="utf-8"))
        result = run_sweep(grid, workers=args.workers, scheduler=args.scheduler,
                           cache=None if args.no_cache else args.cache, progress=not args.quiet)
    except (OSError, UnicodeDecodeError, yaml.YAMLError, SweepError) as error:
        print(f"improper-ros sweep: {args.grid}: {error}".splitlines()[0], file=sys.stderr)
        return 2
    print("\n".join(table_lines(result)))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1))
    return 0
