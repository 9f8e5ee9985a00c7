"""`<executable> --help` and `-h`: print the node's parameters and exit 0, before rclpy.init.

Without this, rclpy.init ignores the unknown `--help` and the node starts: a user asking what an
executable takes got a running node instead. No node is created and ROS is not initialised; only
the arguments before `--ros-args` are the executable's own.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

from improper_ros.nodes.parameter_text import help_text

HELP_FLAGS = ("--help", "-h")


def asks_for_help(argv: list[str]) -> bool:
    """True when an argument before `--ros-args` (argv[0] is the program) is --help or -h."""
    own = argv[1:argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    return any(flag in own for flag in HELP_FLAGS)


def executable_of(make_node: Callable[[], object]) -> str:
    """'mixer' for MixerNode: its module is improper_ros.nodes.mixer_node (also when run as __main__ by -m)."""
    module = sys.modules[make_node.__module__]
    name = module.__spec__.name if module.__spec__ is not None else module.__name__
    return name.rsplit(".", 1)[-1].removesuffix("_node")


def answer_help(executable: str, args: list[str] | None = None) -> None:
    """Print `executable`'s help and exit 0 when `args` (sys.argv when None) ask for it."""
    if asks_for_help(sys.argv if args is None else args):
        sys.stdout.write(help_text(executable))
        sys.exit(0)
