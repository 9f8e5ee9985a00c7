"""The gradient check on the robot's two courses and on the queues: the issue's "Gradient check" measurement.

    .venv/bin/python bench/gradient_check.py --seeds 0,1,2 --json build/gradient_check.json

(or one process per course, `--courses chicane --no-queues --json build/gc_chicane.json` and so on, then
`--merge build/gc_*.json --json build/gradient_check.json`).

For each course (robot:<course>, the followers of the course's shipped configuration:
experiments/robot/twin.py) at the uniform mixture, the robot's gradient learner's mean update with theta
frozen there (twin.GRADIENT_LEARNER: blocks; the shipped learner, halving, makes no update), and NAC's (robust
defaults) beside it, each against the finite-difference gradient of the mean reward after --warmup
ticks, with common random numbers per seed (evaluate/gradient_check.py); both learners are compared
with the same estimate (computed once per course). Then NAC on two queues at (0.4, 0.4) from
pi = (0.8, 0.2), at the sizes of test/test_gradient_check_points_where_the_metric_improves.py.
Each check carries the issue's target for it (the robot's gradient learner: cosine of the means >= 0.5;
NAC on the queues: > 0; NAC on the robot: none, shown for the comparison).
experiments/benchmarks/sections.py:gradient_lines renders the BENCHMARKS.md section from the JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from tqdm import tqdm

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.evaluate.gradient_check import diagnose_gradient  # noqa: E402
from improper_ros.experiments.cli.diagnose import task_of  # noqa: E402
from improper_ros.experiments.robot.twin import GRADIENT_LEARNER, SHIPPED  # noqa: E402

# the issue's, on the cosine of the seed means: >= 0.5 (gradient learner, robot), > 0 (NAC, queues)
ROBOT_TARGET, QUEUES_TARGET = 0.5, 0.0
QUEUES = {"task": "queues:0.4,0.4", "mixture": [0.8, 0.2], "ticks": 5_000, "fd_step": 0.3, "fd_ticks": 5_000,
          "warmup": 1_000}


def check(task: str, label: str, settings: dict[str, Any] | None, mixture: list[float] | None, seeds: list[int],
          sizes: dict[str, Any], target: dict[str, Any] | None, finite_differences: Any = None) -> dict[str, Any]:
    make_env, count, shipped = task_of(task)
    settings = shipped if settings is None else settings
    mixture = mixture or [1.0 / count] * count
    differences = 0 if finite_differences is not None else 2 * count * sizes["fd_ticks"]
    with tqdm(total=len(seeds) * (sizes["ticks"] + differences), desc=f"{task} {label}", unit="step") as bar:
        result = diagnose_gradient(settings, make_env, mixture, seeds=seeds, progress=bar.update,
                                   finite_differences=finite_differences, **sizes)
    return {"task": task, "label": label, "learner": settings, "target": target, **result.as_dict(),
            "finite_differences_per_seed": result.finite_differences.tolist()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--courses", nargs="*", default=list(SHIPPED), choices=list(SHIPPED))
    parser.add_argument("--no-queues", action="store_true", help="leave out the queues' check")
    parser.add_argument("--seeds", default="0,1,2", help="comma-separated seeds")
    parser.add_argument("--ticks", type=int, default=20_000, help="steps of each frozen learner per seed")
    parser.add_argument("--fd-ticks", type=int, default=3_600, help="steps of each fixed-mixture run")
    parser.add_argument("--fd-step", type=float, default=0.5)
    parser.add_argument("--warmup", type=int, default=600)
    parser.add_argument("--json", type=Path, required=True)
    parser.add_argument("--merge", type=Path, nargs="+", default=None,
                        help="join these outputs' checks (one process per course) into --json")
    args = parser.parse_args()
    if args.merge:
        parts = [json.loads(path.read_text()) for path in args.merge]
        if any(part.get("seeds") != parts[0].get("seeds") for part in parts):
            parser.error("--merge: the outputs were run on different seeds")
        args.json.write_text(json.dumps({"command": " ; ".join(part["command"] for part in parts),
                                         "seeds": parts[0]["seeds"],
                                         "checks": [c for part in parts for c in part["checks"]]}, indent=1))
        return 0
    seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    if not seeds:
        parser.error("--seeds: at least one")
    sizes = {"ticks": args.ticks, "fd_ticks": args.fd_ticks, "fd_step": args.fd_step, "warmup": args.warmup}
    out: dict[str, Any] = {"command": " ".join(["bench/gradient_check.py", *sys.argv[1:]]), "seeds": seeds,
                           "checks": []}

    def save(entry: dict[str, Any]) -> None:
        out["checks"].append(entry)
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1))

    try:
        for course in args.courses:
            task = f"robot:{course}"
            blocks = check(task, "blocks", GRADIENT_LEARNER, None, seeds, sizes, {"at_least": ROBOT_TARGET})
            save(blocks)
            save(check(task, "nac", {"algorithm": "nac"}, None, seeds, sizes, None,
                       finite_differences=blocks["finite_differences_per_seed"]))
        if not args.no_queues:
            queue_sizes = {k: v for k, v in QUEUES.items() if k not in ("task", "mixture")}
            save(check(QUEUES["task"], "nac", {"algorithm": "nac"}, QUEUES["mixture"], seeds, queue_sizes,
                       {"above": QUEUES_TARGET}))
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
