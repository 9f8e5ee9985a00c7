"""`improper-ros bench`: BENCHMARKS.md from the benches' JSON (experiments/benchmarks/registry.py);
`--run` runs the benches first; `bench latency` if that bench is installed.

register(subparsers) takes the top-level subparsers (improper_ros.cli).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from improper_ros.experiments.benchmarks.registry import BENCHES, named, short_name


def register(subparsers: argparse._SubParsersAction) -> None:
    names = sorted({short_name(b) for b in BENCHES})
    parser = subparsers.add_parser(
        "bench", help="benchmarks: write BENCHMARKS.md from every registered bench's JSON",
        description="Render BENCHMARKS.md whole, one section per registered bench, each from the JSON its "
                    "command writes; --run runs the commands first (what `make bench` does). "
                    f"Benches: {', '.join(names)}.")
    parser.add_argument("--out", type=Path, default=Path("BENCHMARKS.md"))
    parser.add_argument("--root", type=Path, default=Path("."),
                        help="the checkout the commands run in and the JSON paths are under (default: here)")
    parser.add_argument("--run", nargs="*", default=None, metavar="BENCH",
                        help="run these benches' commands first (none named: every one)")
    parser.add_argument("--missing", action="store_true", help="with --run: only the benches whose JSON is missing")
    parser.add_argument("--list", action="store_true", help="print every bench's name, JSON and command, and exit")
    parser.set_defaults(func=run)
    benches = parser.add_subparsers(dest="bench")
    try:
        from improper_ros.experiments.demos.latency_bench import register as register_latency
    except ImportError:
        return
    register_latency(benches)


def run(args: argparse.Namespace) -> int:
    from improper_ros.experiments.benchmarks import document

    if args.list:
        for bench in {b.command: b for b in BENCHES}.values():
            print(f"{short_name(bench)}\t{bench.json}\t{bench.command}")
        return 0
    failed: list[str] = []
    if args.run is not None:
        try:
            chosen = named(args.run or None)
        except ValueError as error:
            print(f"improper-ros bench: {error}")
            return 2
        failed = document.run(chosen, args.root, missing_only=args.missing)
    document.write(args.out, args.root)
    print(f"wrote {args.out}" + (f"; {len(failed)} bench(es) wrote no fresh JSON" if failed else ""))
    return 1 if failed else 0
