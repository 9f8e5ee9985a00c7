"""The robot's five policies on both courses, in process (the twin of the ROS graph), over seeds.

    .venv/bin/python bench/robot_mixture.py --seeds 5 --ticks 4000 --json build/robot.json

(one process per course, then `--merge build/robot_chicane.json build/robot_rounded_rectangle.json
--json build/robot.json`, gives the same file in half the time on two cores).

Per course: the rule of experiments/paper/follower_rule.py picks the three followers; then, for each
seed, each follower alone, the uniform mixture, every mixture of a GRID_STEP simplex grid and the
mixture NAC (robust defaults) learned online over --ticks 20 Hz ticks from uniform are each held
for EVAL_SECONDS of sim time with that seed's controller draws. Reported: per policy, the median
over seeds of mean |cross-track error|, max |cross-track error|, departures and lap time; the best
base follower and the best grid mixture are chosen per seed by mean |cross-track error| among those
with the fewest departures.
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

from improper_ros.envs.courses import COURSES  # noqa: E402
from improper_ros.experiments.paper.follower_rule import pick_followers, specs_from  # noqa: E402
from improper_ros.experiments.paper.robot_mixtures import (  # noqa: E402
    EVAL_SECONDS,
    GRID_STEP,
    evaluate_fixed,
    learn_mixture,
    simplex_grid,
)


def best_of(results: list[dict]) -> dict:
    fewest = min(r["departures"] for r in results)
    return min((r for r in results if r["departures"] == fewest), key=lambda r: r["mean_abs_cte"])


def median(rows: list[dict], key: str) -> float:
    return float(np.nanmedian([r[key] for r in rows]))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--ticks", type=int, default=4000)
    parser.add_argument("--courses", nargs="+", default=list(COURSES))
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--merge", type=Path, nargs="+", default=None, help="join these outputs' courses into --json")
    args = parser.parse_args()
    if args.merge:
        parts = [json.loads(path.read_text()) for path in args.merge]
        merged = {**parts[0], "courses": {k: v for part in parts for k, v in part["courses"].items()},
                  "command": " ; ".join(part["command"] for part in parts)}
        args.json.write_text(json.dumps(merged, indent=1))
        return 0
    out = {"seeds": args.seeds, "ticks": args.ticks, "eval_seconds": EVAL_SECONDS, "grid_step": GRID_STEP,
           "command": " ".join(["bench/robot_mixture.py", *sys.argv[1:]]), "courses": {}}
    for course in args.courses:
        picked = pick_followers(course, progress=True)
        specs = specs_from(picked)
        grid = simplex_grid(len(specs))
        per_policy: dict[str, list[dict]] = {"best_base": [], "uniform": [], "best_fixed": [], "learned": []}
        per_policy.update({spec.name: [] for spec in specs})
        # a follower alone draws nothing: its run is the same for every seed
        alone = [evaluate_fixed(specs, course, np.eye(len(specs))[i], 0).as_dict() for i in range(len(specs))]
        for seed in tqdm(range(args.seeds), desc=f"{course} seeds", unit="seed"):
            for spec, result in zip(specs, alone, strict=True):
                per_policy[spec.name].append(result)
            per_policy["best_base"].append(best_of(alone))
            per_policy["uniform"].append(evaluate_fixed(specs, course, [1 / len(specs)] * len(specs), seed).as_dict())
            on_grid = [evaluate_fixed(specs, course, p, seed).as_dict() for p in tqdm(grid, leave=False, desc="grid")]
            per_policy["best_fixed"].append(best_of(on_grid))
            learned = learn_mixture(specs, course, args.ticks, seed)
            per_policy["learned"].append(evaluate_fixed(specs, course, learned, seed).as_dict())
        summary = {name: {key: median(rows, key) for key in ("mean_abs_cte", "max_abs_cte", "departures",
                                                             "mean_lap_time")}
                   for name, rows in per_policy.items()}
        learned, base, fixed = (summary[k]["mean_abs_cte"] for k in ("learned", "best_base", "best_fixed"))
        out["courses"][course] = {
            "rule": picked, "summary": summary, "runs": per_policy,
            "learned_over_best_base": learned / base, "learned_over_best_fixed": learned / fixed,
        }
        print(f"{course}: learned/best base {learned / base:.3f}, learned/best fixed {learned / fixed:.3f}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
