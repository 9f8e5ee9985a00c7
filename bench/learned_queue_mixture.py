"""How good is the mixture `improper-ros learn` gives from queue-demo bags? Its true value beside the best fixed one.

    for s in 1 2 3 4 5; do improper-ros demo queue --seed $s --runs build/queue_bags/q$s; done
    .venv/bin/python bench/learned_queue_mixture.py build/queue_bags/q*/latest/bag --json build/learned_queue.json

The bags are `make demo` runs (two queues at (0.4, 0.4), NAC exploring from pi(serve0) = 0.8). The
learned mixture and every mixture of a grid are simulated in-process for `--value-ticks` ticks
on seeds the demos did not use: the tail backlog is the mean total backlog (minus the demo's reward) after
a warm-up of a quarter of that, averaged over `--value-seeds`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.api.learn_from_bags import learn_from_bags  # noqa: E402
from improper_ros.experiments.guard.queue_trials import queue_value  # noqa: E402

VALUE_SEED = 20_000


def tail_backlog(p0: float, ticks: int, seeds: int) -> float:
    """Mean backlog over `ticks` ticks after a warm-up of a quarter of them, averaged over seeds."""
    return float(np.mean([-queue_value([p0, 1 - p0], ticks, seed, warmup=ticks // 4)
                          for seed in range(VALUE_SEED, VALUE_SEED + seeds)]))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bags", nargs="+")
    parser.add_argument("--horizon", type=int, default=200)
    parser.add_argument("--grid", type=float, nargs=3, default=[0.40, 0.60, 0.02], metavar=("LOW", "HIGH", "STEP"))
    parser.add_argument("--value-ticks", type=int, default=200_000)
    parser.add_argument("--value-seeds", type=int, default=3)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    learned = learn_from_bags(args.bags, None, horizon=args.horizon)
    p0 = learned.probabilities[0]
    low, high, step = args.grid
    grid = sorted({round(x, 6) for x in np.arange(low, high + step / 2, step)} | {round(p0, 6)})
    backlog = {p: tail_backlog(p, args.value_ticks, args.value_seeds) for p in tqdm(grid, desc="true backlogs")}
    best = min(backlog, key=backlog.get)
    report = {
        "command": "bench/learned_queue_mixture.py " + " ".join(sys.argv[1:]),
        "learned": learned.probabilities, "chosen": learned.result["chosen"], "ticks": learned.result["ticks"],
        "learned_tail_backlog": backlog[round(p0, 6)], "best_fixed": [best, 1 - best],
        "best_fixed_tail_backlog": backlog[best], "ratio": backlog[round(p0, 6)] / backlog[best],
        "grid": {str(p): b for p, b in backlog.items()},
    }
    text = json.dumps(report, indent=2)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text + "\n")
    print(f"learned {p0:.3f}: tail backlog {report['learned_tail_backlog']:.3f}; best fixed {best:.3f}: "
          f"{report['best_fixed_tail_backlog']:.3f} (ratio {report['ratio']:.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
