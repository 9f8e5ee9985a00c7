"""The engine's command-line options, shared by `experiment paper` and `sweep`."""

from __future__ import annotations

import argparse

from improper_ros.experiments.trials.engine import default_workers


def _workers(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value}: a count of worker processes (0: this process)")
    return value


def add_engine_arguments(parser: argparse.ArgumentParser) -> None:
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_workers, default=None, metavar="N",
                       help=f"local worker processes (default: the CPU count, {default_workers()} here; "
                            "0 runs every trial in this process)")
    where.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786",
                       help="run the trials on this Dask scheduler's workers (`dask scheduler`, `dask worker ADDR`)")
    parser.add_argument("--no-cache", action="store_true",
                        help="do not keep finished trials in OUT/.trials (a restart then runs everything again)")
