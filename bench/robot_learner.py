"""The shipped robot learner, in process, on both courses: the issue's "Robot, in process" measurement.

    .venv/bin/python bench/robot_learner.py --seeds 10 --json build/robot_learner.json

(one process per course, then `--merge build/robot_learner_chicane.json build/robot_learner_rounded_rectangle.json
--json build/robot_learner.json`, takes half the time on two cores). Per course the followers and
the learner are the course's shipped configuration's (experiments/robot/twin.py: config/robot_demo.yaml,
config/robot_rounded_rectangle.yaml), or --settings (a JSON object of learner settings) in its place.
For each seed the learner learns --ticks 20 Hz ticks from uniform on one continuing run of the twin;
its start and its answer at each checkpoint are judged in steady state over whole laps (after a
warm-up lap, the next two), as is every point of a --grid-step simplex grid and each follower alone,
on the same judging seeds; the best fixed mixture for a seed is picked on the other seeds.
experiments/robot/learner_section.py renders the BENCHMARKS.md section from the JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.api.learn import make_learner  # noqa: E402
from improper_ros.core.simplex_grid import simplex_grid  # noqa: E402
from improper_ros.envs.diffdrive import DiffDriveConfig  # noqa: E402
from improper_ros.envs.diffdrive_mixing import MixedFollowersEnv  # noqa: E402
from improper_ros.experiments.benchmarks.results_file import write_results  # noqa: E402
from improper_ros.experiments.robot.learner_bench import (  # noqa: E402
    CHECKPOINTS,
    JUDGE_OFFSET,
    SeedResult,
    judge_laps,
    learn,
    out_of_sample_best,
    summary,
)
from improper_ros.experiments.robot.learner_section import learner_lines  # noqa: E402
from improper_ros.experiments.robot.twin import SHIPPED, followers_of, learner_settings_of, shipped_config  # noqa: E402


def bench_course(course: str, seeds: list[int], ticks: int, grid_step: float, settings: dict | None) -> dict[str, Any]:
    config = shipped_config(course)
    specs = followers_of(config)
    settings = settings if settings is not None else learner_settings_of(config)
    m = len(specs)

    def env() -> MixedFollowersEnv:
        return MixedFollowersEnv(specs, DiffDriveConfig(course=course))

    def judged(probabilities: list[float], seed: int) -> dict:
        twin = env()
        try:
            return judge_laps(twin, probabilities, JUDGE_OFFSET + seed)
        finally:
            twin.close()

    points = simplex_grid(m, grid_step)
    alone = [judged(list(np.eye(m)[i]), 0) for i in range(m)]  # a follower alone draws nothing
    best_follower = min(alone, key=lambda r: (r["departures"], r["mean_abs_cte"]))
    table = np.zeros((len(points), len(seeds), 2))
    for i, point in enumerate(tqdm(points, desc=f"{course}: fixed mixtures", unit="mixture")):
        for j, seed in enumerate(seeds):
            result = alone[point.index(1.0)] if max(point) == 1.0 else judged(list(point), seed)
            table[i, j] = (result["mean_abs_cte"], result["departures"])
    results = []
    for j, seed in enumerate(tqdm(seeds, desc=f"{course}: learning", unit="seed")):
        run = learn(env, lambda s, twin: make_learner({**settings, "seed": s}, m, twin.state_dim, task=twin), seed,
                    ticks)
        judged_answers = {step: judged(answer, seed) for step, answer in run["answers"].items()}
        best = out_of_sample_best(table, j)
        last = max(judged_answers)
        results.append(SeedResult(
            seed=seed, start=judged_answers[0], learned=judged_answers[last],
            checkpoints={str(k): v for k, v in judged_answers.items()},
            best_fixed={"mean_abs_cte": float(table[best, j, 0]), "departures": int(table[best, j, 1])},
            best_fixed_mixture=list(points[best]), learned_mixture=run["answers"][last],
            run_departures=int(run["departures"])))
    return {"followers": [spec.as_dict() for spec in specs], "settings": settings, "grid_step": grid_step,
            "alone": {spec.name: result for spec, result in zip(specs, alone, strict=True)},
            "best_follower": best_follower, "seeds": [r.as_dict() for r in results],
            "summary": summary(results, best_follower),
            "grid": {"points": [list(p) for p in points], "mean_abs_cte": table[..., 0].tolist(),
                     "departures": table[..., 1].tolist()}}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--courses", nargs="+", default=list(SHIPPED))
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--first-seed", type=int, default=0, help="seeds first-seed .. first-seed + seeds - 1")
    parser.add_argument("--ticks", type=int, default=CHECKPOINTS[-1])
    parser.add_argument("--grid-step", type=float, default=0.1)
    parser.add_argument("--settings", type=json.loads, default=None, help="learner settings (JSON) for every course")
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--merge", type=Path, nargs="+", default=None, help="join these outputs' courses into --json")
    args = parser.parse_args()
    if args.merge:
        parts = [json.loads(path.read_text()) for path in args.merge]
        merged = {**parts[0], "courses": {k: v for part in parts for k, v in part["courses"].items()},
                  "command": " ; ".join(part["command"] for part in parts)}
        args.json.write_text(json.dumps(merged, indent=1))
        print("\n".join(learner_lines(merged)))
        return 0
    out = {"command": " ".join(["bench/robot_learner.py", *sys.argv[1:]]), "seeds": args.seeds,
           "first_seed": args.first_seed, "ticks": args.ticks,
           "grid_step": args.grid_step, "courses": {}}
    for course in args.courses:
        seeds = list(range(args.first_seed, args.first_seed + args.seeds))
        out["courses"][course] = bench_course(course, seeds, args.ticks, args.grid_step, args.settings)
        write_results(args.json, out)  # after every course: a long run keeps what it has
    print("\n".join(learner_lines(out)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
