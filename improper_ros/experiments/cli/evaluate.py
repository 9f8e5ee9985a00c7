"""`improper-ros evaluate BAG --out DIR`: the offline report of a recorded mixer run.

`improper-ros evaluate BAG --candidate P1 P2 ... [--candidate ...]` estimates,
from the same bag, the value of other fixed mixtures (see ``off_policy``);
`--candidate-checkpoint CKPT` that of the policy a mixer checkpoint holds, contextual
softmax(Theta f(s)) or stationary, at the logged states (``checkpoint_candidate``).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from improper_ros.bag.errors import BagError
from improper_ros.evaluate.off_policy import DEFAULT_SEGMENT, estimate_bag
from improper_ros.evaluate.report import DEFAULT_GAMMA, write_report


def register(subparsers: Any) -> None:
    """Add the ``evaluate`` subcommand."""
    parser = subparsers.add_parser("evaluate", help="report (markdown, JSON, PNG) from a bag")
    parser.add_argument("bag", help="bag folder, or a single .mcap / .db3 file")
    parser.add_argument(
        "--out", default=None, help="folder for report.md, summary.json, plots (required without --candidate)"
    )
    parser.add_argument("--gamma", type=float, default=DEFAULT_GAMMA, help="discount factor")
    parser.add_argument("--namespace", default=None, help="namespace of the mixer topics")
    parser.add_argument("--json", action="store_true", help="print summary.json (or the estimates) to stdout")
    parser.add_argument(
        "--candidate",
        action="append",
        nargs="+",
        type=float,
        metavar="P",
        help="a fixed mixture (one probability per controller) to evaluate off-policy; repeat for more",
    )
    parser.add_argument(
        "--candidate-checkpoint",
        action="append",
        metavar="CKPT",
        help="a mixer checkpoint whose policy pi(. | s) to evaluate off-policy at the logged states; repeat for more",
    )
    parser.add_argument(
        "--segment", type=int, default=DEFAULT_SEGMENT, help="ticks per segment (episode) of the off-policy estimate"
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not 0.0 <= args.gamma <= 1.0:
        print("error: --gamma must be in [0, 1]", file=sys.stderr)
        return 2
    if args.candidate or args.candidate_checkpoint:
        return _off_policy(args)
    if args.out is None:
        print("error: --out is required unless --candidate or --candidate-checkpoint is given", file=sys.stderr)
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


def _interval(estimate: float, interval: list[float]) -> str:
    return f"{estimate:.4g} [{interval[0]:.4g}, {interval[1]:.4g}]"


def _off_policy(args: argparse.Namespace) -> int:
    """Print the off-policy estimates of every --candidate (table, or JSON with --json)."""
    if args.segment < 1:
        print("error: --segment must be at least 1", file=sys.stderr)
        return 2
    try:
        result = estimate_bag(
            args.bag,
            args.candidate or [],
            namespace=args.namespace,
            checkpoints=args.candidate_checkpoint or [],
            progress=not args.json,
            segment_length=args.segment,
            gamma=args.gamma,
        )
    except BagError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if args.out is not None:
        write_report(args.bag, args.out, gamma=args.gamma, namespace=args.namespace, progress=False)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        estimates = result["estimates"]
        first = estimates[0]
        level = round(100 * first["level"])
        print(
            f"off-policy value of each candidate over {first['segment_length']} ticks (gamma={first['gamma']}), "
            f"from {first['segments']} segments of {result['ticks']} ticks; "
            f"controllers {', '.join(result['controllers'])}; truncation bias <= {first['truncation_bias_bound']:.3g}"
        )
        rows = [("candidate", f"PDIS [{level}% CI]", f"WIS [{level}% CI]", "ESS (discounted/full)", "warning")]
        for e in estimates:
            rows.append(
                (
                    e["label"],
                    _interval(e["pdis"], e["pdis_interval"]),
                    _interval(e["wis"], e["wis_interval"]),
                    f"{e['discounted_ess']:.1f} / {e['ess']:.1f}",
                    e["warning"] or "",
                )
            )
        widths = [max(len(row[column]) for row in rows) for column in range(len(rows[0]) - 1)]
        for row in rows:
            print("  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=False)) + "  " + row[-1])
    if result["damage"]:
        print(f"warning: {result['damage']}", file=sys.stderr)
    return 1 if result["damage"] else 0
