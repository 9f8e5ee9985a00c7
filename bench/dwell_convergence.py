"""What a dwell costs the queue mixture: hold_ticks 1 against 10, in-process through MixerCore.

    .venv/bin/python bench/dwell_convergence.py --seeds 30 --ticks 50000 --json build/dwell.json

Two-queue system at (0.4, 0.4), {serve:0, serve:1}, NAC with the package defaults, from
pi(serve0) = 0.8 (the queue demo). Per hold_ticks, over the seeds: the tick pi(serve0) first enters
|pi - 0.5| < 0.05, the tick from which it stays in the band to the end of the run, the fraction of
ticks in the band after the first entry, and switches of the forwarded controller per tick.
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

from improper_ros.experiments.paper.dwell_run import (  # noqa: E402
    first_entry,
    in_band,
    run_queue_with_dwell,
    settled_at,
)


def summarise(values: list[float | None]) -> dict[str, float | None]:
    known = [v for v in values if v is not None]
    if not known:
        return {"min": None, "median": None, "max": None, "missing": len(values)}
    return {"min": float(min(known)), "median": float(np.median(known)), "max": float(max(known)),
            "missing": len(values) - len(known)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--ticks", type=int, default=50_000)
    parser.add_argument("--hold", type=int, nargs="+", default=[1, 10])
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    results = {}
    with tqdm(total=len(args.hold) * args.seeds, desc="dwell runs", unit="run") as bar:
        for hold in args.hold:
            firsts, settles, after_entry, switch_rate = [], [], [], []
            for seed in range(args.seeds):
                run = run_queue_with_dwell(seed, hold, args.ticks)
                first = first_entry(run.pi)
                firsts.append(first)
                settles.append(settled_at(run.pi))
                after_entry.append(None if first is None else float(np.mean(in_band(run.pi[first:]))))
                switch_rate.append(run.switches / args.ticks)
                bar.update()
            results[f"hold_ticks_{hold}"] = {
                "first_entry": summarise(firsts), "settled": summarise(settles),
                "in_band_after_entry": summarise(after_entry), "switches_per_tick": summarise(switch_rate),
            }
    results["settings"] = {"seeds": args.seeds, "ticks": args.ticks}
    results["command"] = " ".join(["bench/dwell_convergence.py", *sys.argv[1:]])
    for name, r in results.items():
        if name == "settings":
            continue
        print(f"{name}: first entry {r['first_entry']}, settled {r['settled']}, "
              f"in band after entry {r['in_band_after_entry']}, switches/tick {r['switches_per_tick']}")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=1))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
