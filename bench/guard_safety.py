"""Is the guarded switch safe? 100 trials with a truly worse candidate, and how soon it takes a truly better one.

    .venv/bin/python bench/guard_safety.py --trials 100 --ticks 10000 --json build/guard_safety.json

Two queues at (0.4, 0.4), {serve:0, serve:1}, in-process through MixerCore (the mixer node's core)
with switch_guard ope_lower_bound, lock-step; reward -(q1 + q2), reward limits [-100, 0]. Worse: the
trusted mixture (0.5, 0.5), the candidate (0.55, 0.45). Better: trusted (0.55, 0.45), candidate
(0.5, 0.5). Each trial runs `--ticks` ticks (or until the switch) on its own seed; the true values
are each fixed mixture's mean reward over `--value-ticks` ticks on seeds apart from the trials'.
At guard_confidence 0.95 the guard may switch to the worse candidate in at most 5 % of the trials.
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

from improper_ros.core.switch_guard import GUARD_BOUNDS, GuardSettings  # noqa: E402
from improper_ros.experiments.guard.queue_trials import queue_guard_trial, queue_value  # noqa: E402

SCENARIOS = {"worse": ([0.5, 0.5], [0.55, 0.45]), "better": ([0.55, 0.45], [0.5, 0.5])}
VALUE_SEED = 10_000  # the true values' seeds start here, apart from the trials' 0..trials-1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--ticks", type=int, default=10_000)
    parser.add_argument("--bound", nargs="+", choices=GUARD_BOUNDS, default=list(GUARD_BOUNDS))
    parser.add_argument("--confidence", type=float, default=0.95)
    parser.add_argument("--window", type=int, default=5000)
    parser.add_argument("--period", type=int, default=500)
    parser.add_argument("--segment", type=int, default=50)
    parser.add_argument("--value-ticks", type=int, default=200_000)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    mixtures = sorted({tuple(m) for pair in SCENARIOS.values() for m in pair})
    values = {" ".join(map(str, m)): queue_value(m, args.value_ticks, VALUE_SEED) for m in
              tqdm(mixtures, desc="true values", unit="mixture")}
    results = []
    with tqdm(total=len(args.bound) * len(SCENARIOS) * args.trials, desc="guard trials", unit="trial") as bar:
        for bound in args.bound:
            settings = GuardSettings(confidence=args.confidence, window=args.window, period=args.period,
                                     segment=args.segment, bound=bound, reward_low=-100.0, reward_high=0.0)
            for name, (trusted, candidate) in SCENARIOS.items():
                switched_at = []
                for seed in range(args.trials):
                    switched_at.append(queue_guard_trial(trusted, candidate, settings, seed, args.ticks).switched_at)
                    bar.update()
                known = [t for t in switched_at if t is not None]
                results.append({
                    "bound": bound, "scenario": name, "trusted": trusted, "candidate": candidate,
                    "trusted_value": values[" ".join(map(str, trusted))],
                    "candidate_value": values[" ".join(map(str, candidate))],
                    "switched": len(known), "trials": args.trials, "switched_at": switched_at,
                    "ticks_to_switch": None if not known else {
                        "median": float(np.median(known)), "p90": float(np.percentile(known, 90)),
                        "max": float(max(known))},
                })
    command = "bench/guard_safety.py " + " ".join(sys.argv[1:])
    report = {"command": command, "settings": {**vars(args), "json": str(args.json)}, "results": results}
    text = json.dumps(report, indent=2)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text + "\n")
    for row in results:
        print(f"{row['bound']:>20} {row['scenario']:>6}: switched {row['switched']}/{row['trials']}, "
              f"ticks {row['ticks_to_switch']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
