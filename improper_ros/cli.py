"""`improper-ros`: one command for everything that is not a ROS executable.

Each subcommand lives in its own module, which exposes
``register(subparsers) -> None``; that function adds its parser and sets
``func`` (called with the parsed args, returning an exit code).
"""

from __future__ import annotations

import argparse
import importlib
import sys

# subcommand -> module providing register(subparsers)
SUBCOMMANDS = {
    "demo": "improper_ros.experiments.cli.demo",
    "experiment": "improper_ros.experiments.cli.experiment",
    "evaluate": "improper_ros.experiments.cli.evaluate",
    "learn": "improper_ros.experiments.cli.learn",
    "bag": "improper_ros.experiments.cli.bag",
    "bench": "improper_ros.experiments.cli.bench",
    "sweep": "improper_ros.experiments.cli.sweep",
    "diagnose": "improper_ros.experiments.cli.diagnose",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="improper-ros",
        description="Learned improper mixtures of existing controllers (ACIL) for ROS 2.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True)
    for module_name in SUBCOMMANDS.values():
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as error:
            if error.name != module_name:
                raise
            continue  # subcommand not shipped in this build
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
