"""Contextual mixtures softmax(Theta f(s)) against LQF and the best stationary mixtures, in-process.

    .venv/bin/python bench/contextual.py --seeds 10 --steps 100000 --json build/contextual.json

Two queues {serve:0, serve:1} at (0.4, 0.4) from pi(serve0) = 0.8 (target: tail backlog <= 2.0) and
at (0.4, 0.3) from 0.2 (target: <= 1.3x LQF's), the path graph's five controllers at 0.495 (mean
delay against MER's) and the chain MDP (V(s_1) against the (0.5, 0.5) mixture); what each measures
is in improper_ros/experiments/contextual/bench.py. BENCHMARKS.md renders the JSON (`make bench`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tqdm import tqdm

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.experiments.contextual import bench as contextual  # noqa: E402

# pi(MER) = 0.975 in every state, the rest on the others: the contextual learner starts next to the best
# stationary mixture (from uniform it built queues to the buffer on 1 of 2 seeds in 300,000 slots)
PATH_START = [0.0, 4.0, -2.0, -2.0, -2.0]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--path-seeds", type=int, default=10)
    parser.add_argument("--path-steps", type=int, default=100_000)
    parser.add_argument("--chain-steps", type=int, default=50_000)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    grid = len(contextual.STATIONARY_GRID) * 2
    total = (2 * args.steps * (3 * args.seeds + grid) + 3 * args.path_seeds * args.path_steps
             + args.seeds * args.chain_steps)
    with tqdm(total=total, desc="contextual", unit="step", unit_scale=True) as bar:
        result = {
            "command": " ".join(["bench/contextual.py", *sys.argv[1:]]),
            "equal_rates": contextual.two_queue((0.4, 0.4), 0.8, args.seeds, args.steps, target=2.0,
                                                progress=bar.update),
            "unequal_rates": contextual.two_queue((0.4, 0.3), 0.2, args.seeds, args.steps, target_lqf_ratio=1.3,
                                                  progress=bar.update),
            "path_graph": contextual.path_graph(args.path_seeds, args.path_steps, PATH_START, progress=bar.update),
            "chain": contextual.chain(args.seeds, args.chain_steps, progress=bar.update),
        }
    text = json.dumps(result, indent=1)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
