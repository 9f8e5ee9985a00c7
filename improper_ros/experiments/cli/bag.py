"""`improper-ros bag ...`: inspect and play rosbag2 bags without the ros2 CLI.

Errors in a bag are reported as one line naming the file and what could be
salvaged, with exit code 1, never as a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from improper_ros.bag.errors import BagError
from improper_ros.bag.reader import bag_info


def register(subparsers: Any) -> None:
    """Add the ``bag`` subcommand with its ``info`` and ``play`` actions."""
    parser = subparsers.add_parser("bag", help="inspect and play rosbag2 bags (MCAP or sqlite3)")
    actions = parser.add_subparsers(dest="bag_command", required=True)

    info = actions.add_parser("info", help="topics, types, counts and duration of a bag")
    info.add_argument("path", help="bag folder, or a single .mcap / .db3 file")
    info.add_argument("--json", action="store_true", help="print the summary as JSON")
    info.set_defaults(func=run_info)

    play = actions.add_parser("play", help="republish a bag on ROS 2 with its original timing")
    play.add_argument("path", help="bag folder, or a single .mcap / .db3 file")
    play.add_argument("--rate", type=float, default=1.0, help="playback speed factor (default 1)")
    play.add_argument("--clock", action="store_true", help="publish bag time on /clock")
    play.add_argument("--topics", nargs="+", default=None, help="play only these topics")
    play.add_argument(
        "--remap", nargs="+", default=[], metavar="FROM:=TO", help="publish FROM on TO"
    )
    play.add_argument("--loop", action="store_true", help="start again at the end")
    play.set_defaults(func=run_play)


def _format_info(info: dict[str, Any]) -> str:
    lines = [
        f"Bag:       {info['path']}",
        f"Storage:   {info['storage']} ({len(info['files'])} file(s))",
        f"Duration:  {info['duration_s']:.3f} s",
        f"Messages:  {info['message_count']}",
        "Topics:",
    ]
    width = max((len(name) for name in info["topics"]), default=0)
    for name, topic in info["topics"].items():
        lines.append(f"  {name:<{width}}  {topic['count']:>8}  {topic['type']}")
    return "\n".join(lines)


def run_info(args: argparse.Namespace) -> int:
    try:
        info = bag_info(args.path)
    except BagError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    print(json.dumps(info, indent=2) if args.json else _format_info(info))
    return 0


def parse_remaps(remaps: list[str]) -> dict[str, str]:
    """``["a:=b"]`` -> ``{"/a": "/b"}``; raises ValueError on a malformed entry."""
    mapping = {}
    for remap in remaps:
        source, separator, target = remap.partition(":=")
        if not separator or not source or not target:
            raise ValueError(f"--remap expects FROM:=TO, got {remap!r}")
        mapping["/" + source.lstrip("/")] = "/" + target.lstrip("/")
    return mapping


def run_play(args: argparse.Namespace) -> int:
    from improper_ros.nodes.replay_node import play  # imports rclpy only when playing

    try:
        remaps = parse_remaps(args.remap)
        if args.rate <= 0:
            raise ValueError("--rate must be positive")
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    try:
        play(
            args.path,
            rate=args.rate,
            publish_clock=args.clock,
            topics=args.topics,
            remaps=remaps,
            loop=args.loop,
        )
    except BagError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    return 0
