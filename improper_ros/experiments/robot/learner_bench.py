"""The shipped robot learner on the in-process twin, judged as the issue's honest bench judges it.

Per course and seed s: the learner of the course's shipped configuration (experiments/robot/twin.py)
learns for `ticks` 20 Hz ticks from uniform on one continuing run of the twin (controller draws of
UniformStream(s)); its answer (output_probabilities) at each checkpoint, and its start, are then
held as fixed mixtures and judged in steady state over whole laps (judge_laps) on the judging seed
JUDGE_OFFSET + s. Every fixed mixture of a simplex grid and each follower alone is judged the same
way, on the same judging seeds. The best fixed mixture for seed s is picked on the other seeds (the
grid point with the best mean there) and scored on s: out of sample.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from improper_ros.core.mixture import sample
from improper_ros.core.rollout import UniformStream, run_rollout
from improper_ros.envs.diffdrive import TrackStats
from improper_ros.envs.diffdrive_mixing import MixedFollowersEnv
from improper_ros.experiments.robot.follower_rule import TICK_HZ

JUDGE_OFFSET = 1_000
CHECKPOINTS = (2_500, 5_000, 10_000, 20_000)


@dataclass(frozen=True)
class Laps:
    """The judged window: after `warmup_laps` laps (at most warmup_cap sim s), the next `laps` whole laps
    (at most window_cap sim s). A departure puts the robot back at the start: it counts, the window goes on."""

    warmup_laps: int = 1
    laps: int = 2
    warmup_cap: float = 90.0
    window_cap: float = 180.0


def judge_laps(env: MixedFollowersEnv, probabilities: Sequence[float], seed: int, window: Laps = Laps()) -> dict:
    """A fixed mixture held on `env` (fresh) with the draws of UniformStream(seed): the window's track numbers."""
    robot, probs, uniforms = env.robot, np.asarray(probabilities, dtype=float), UniformStream(seed)
    env.reset()

    def run_until(laps: int, cap_seconds: float) -> None:
        for _ in range(int(round(cap_seconds * TICK_HZ))):
            if len(robot.stats.lap_times) >= laps:
                return
            env.step(sample(probs, uniforms.next()))

    run_until(window.warmup_laps, window.warmup_cap)
    robot.stats = TrackStats()
    began = robot.time
    run_until(window.laps, window.window_cap)
    stats = robot.stats
    return {"mean_abs_cte": stats.mean_abs_cte, "max_abs_cte": stats.max_abs_cte, "departures": stats.departures,
            "laps": len(stats.lap_times), "seconds": robot.time - began}


def learn(make_env: Callable[[], MixedFollowersEnv], build: Callable[[int, MixedFollowersEnv], Any], seed: int,
          ticks: int, checkpoints: Sequence[int] = CHECKPOINTS, progress: Callable[[int], None] | None = None) -> dict:
    """One learning run from the learner's start (build(seed, env)); its answer at every checkpoint (and 0) and the
    run's departures."""
    env, uniforms = make_env(), UniformStream(seed)  # one stream: the run goes on across checkpoints
    try:
        learner = build(seed, env)
        answers = {0: learner.output_probabilities().tolist()}
        done = 0
        for point in sorted({*(c for c in checkpoints if c < ticks), ticks}):
            run_rollout(env, learner, uniforms, steps=point - done, record_every=10**9, progress=progress)
            done = point
            answers[point] = learner.output_probabilities().tolist()
        departures = env.robot.stats.departures
    finally:
        env.close()
    return {"answers": answers, "departures": departures, "stats": learner.stats()}


def out_of_sample_best(table: np.ndarray, seed_index: int) -> int:
    """The grid point with the best mean |cte| on the seeds other than seed_index (fewest departures first)."""
    others = [i for i in range(table.shape[1]) if i != seed_index] or [seed_index]
    return int(np.argmin(table[:, others, 0].mean(axis=1) + 1e3 * table[:, others, 1].mean(axis=1)))


@dataclass
class SeedResult:
    seed: int
    start: dict
    learned: dict  # at the last checkpoint
    checkpoints: dict
    best_fixed: dict
    best_fixed_mixture: list[float]
    learned_mixture: list[float]
    run_departures: int

    def as_dict(self) -> dict:
        return asdict(self)


def summary(results: list[SeedResult], best_follower: dict) -> dict[str, Any]:
    """Medians over the seeds: learned over best fixed (out of sample) and over the best follower alone."""
    def median(values: list[float]) -> float:
        return float(np.median(values))

    learned = [r.learned["mean_abs_cte"] for r in results]
    fixed = [r.best_fixed["mean_abs_cte"] for r in results]
    start = [r.start["mean_abs_cte"] for r in results]
    return {
        "learned_mean_abs_cte": median(learned), "best_fixed_mean_abs_cte": median(fixed),
        "start_mean_abs_cte": median(start), "best_follower_mean_abs_cte": best_follower["mean_abs_cte"],
        "learned_over_best_fixed": median([a / b for a, b in zip(learned, fixed, strict=True)]),
        "learned_over_best_follower": median(learned) / best_follower["mean_abs_cte"],
        "learned_departures": median([r.learned["departures"] for r in results]),
        "best_fixed_departures": median([r.best_fixed["departures"] for r in results]),
        "best_follower_departures": best_follower["departures"],
    }
