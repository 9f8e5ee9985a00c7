"""The ablation table of the robust add-ons against the paper's ACIL (experiments/paper/ablation.py).

    .venv/bin/python bench/acil_ablation.py [--seeds 10] [--paper-budget 1000000] [--json build/ablation.json]

`make bench` runs it and puts the table into BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.experiments.paper.ablation import ablation_lines, run_ablation  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--paper-budget", type=int, default=1_000_000, help="steps per paper-variant run")
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    summary = run_ablation(args.seeds, args.paper_budget, processes=args.processes)
    summary["command"] = " ".join(["bench/acil_ablation.py", *sys.argv[1:]])
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(summary, indent=1))
    print("\n".join(ablation_lines(summary)))


if __name__ == "__main__":
    main()
