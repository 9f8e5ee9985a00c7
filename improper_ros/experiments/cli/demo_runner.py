"""run_demo: what every `improper-ros demo ...` does around its graph: pick the ROS domain, make SIGTERM stop it
as Ctrl-C does, and print its summary as JSON or as lines for a person; exit 130 when it was interrupted."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Callable
from typing import Any

from improper_ros.evaluate.strict_json import dumps

INTERRUPTED = 130


def run_demo(args: argparse.Namespace, start: Callable[[int], dict[str, Any]],
             lines: Callable[[dict[str, Any]], list[str]]) -> int:
    """start(domain_id) runs the graph and returns its summary; lines(summary) is what a person reads.

    A demo interrupted inside `start` either raises KeyboardInterrupt (every node stopped, the bag kept) or
    returns a summary with "interrupted" set and the partial report in its run_dir.
    """
    domain = args.domain_id if args.domain_id is not None else 100 + os.getpid() % 100
    # SIGTERM stops the demo like Ctrl-C: every node it started is shut down cleanly
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        summary = start(domain)
    except KeyboardInterrupt:
        print("interrupted: every node was stopped; the partial bag is in runs/latest/bag", file=sys.stderr)
        return INTERRUPTED
    interrupted = bool(summary.get("interrupted"))
    if args.json:
        print(dumps(summary, indent=2))  # strict JSON: null, never NaN
    elif interrupted:
        print(f"interrupted; partial report: {summary['run_dir']}/report.md")
    else:
        print("\n".join(lines(summary)))
    return INTERRUPTED if interrupted else 0
