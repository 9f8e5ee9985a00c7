"""In-process ticks/s of the core: 2-queue env + serve:0/serve:1 + NAC learner, one run.

Side by side with the same loop under a fixed mixture (no learning), so the
ratio says what the learner costs. Target: >= 100k ticks/s for the NAC loop.

    .venv/bin/python bench/core_ticks_per_second.py [--steps 200000] [--repeats 3] [--json build/ticks.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.baselines import FixedMixture
from improper_ros.core.learner import Learner
from improper_ros.envs.queues import QueueNetworkConfig
from improper_ros.experiments.paper.queue_run import run_queue

NETWORK = QueueNetworkConfig(rates=(0.4, 0.3))
CONTROLLERS = ("serve:0", "serve:1")


def ticks_per_second(make: Callable[[int, int], Learner], steps: int, repeats: int) -> float:
    """Best of `repeats` runs (the least disturbed by the other jobs on the machine)."""
    best = float("inf")
    for seed in range(repeats):
        start = time.perf_counter()
        run_queue(NETWORK, CONTROLLERS, make, steps, seed, record_every=steps)
        best = min(best, time.perf_counter() - start)
    return steps / best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, default=None, help="also write both rates here (make bench's section)")
    args = parser.parse_args()
    nac = ticks_per_second(lambda m, d: ACIL(ACILConfig(), m, d), args.steps, args.repeats)
    fixed = ticks_per_second(lambda m, d: FixedMixture([0.555, 0.445], m), args.steps, args.repeats)
    print(f"nac   (queue env + 2 serve policies + NAC learner): {nac:10.0f} ticks/s")
    print(f"fixed (same loop, fixed mixture):                   {fixed:10.0f} ticks/s")
    print(f"nac / fixed: {nac / fixed:.2f}   target >= 100k ticks/s: {'met' if nac >= 100_000 else 'NOT met'}")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"nac": nac, "fixed": fixed, "steps": args.steps, "repeats": args.repeats,
                                         "command": " ".join(["bench/core_ticks_per_second.py", *sys.argv[1:]])},
                                        indent=1))


if __name__ == "__main__":
    main()
