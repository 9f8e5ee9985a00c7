"""`improper-ros evaluate BAG --out DIR`: the offline report of a recorded mixer run."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from improper_ros.bag.errors import BagError
from improper_ros.evaluate.report import DEFAULT_GAMMA, write_report


def register(subparsers: Any) -> None:
    """Add the ``evaluate`` subcommand."""
    parser = subparsers.add_parser("evaluate", help="report (markdown, JSON, PNG) from a bag")
    parser.add_argument("bag", help="bag folder, or a single .mcap / .db3 file")
    parser.add_argument("--out", required=True, help="folder for report.md, summary.json, plots")
    parser.add_argument("--gamma", type=float, default=DEFAULT_GAMMA, help="discount factor")
    parser.add_argument("--namespace", default=None, help="namespace of the mixer topics")
    parser.add_argument("--json", action="store_true", help="print summary.json to stdout")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not 0.0 <= args.gamma <= 1.0:
        print("error: --gamma must be in [0, 1]", file=sys.stderr)
        return 2
    try:
        summary = write_report(args.bag, args.out, gamma=args.gamma, namespace=args.namespace, progress=not args.json)
    except BagError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"report written to {args.out}/report.md ({summary['steps']} ticks)")
        if summary["damage"]:
            print(f"warning: {summary['damage']}", file=sys.stderr)
    return 1 if summary["damage"] else 0
