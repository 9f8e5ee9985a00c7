"""A policy over the robot's followers judged in steady state, over whole laps, on the in-process twin.

The robot starts at rest at the course's start. The warm-up runs until `warmup_laps` laps are done
(or `warmup_cap` sim seconds have passed); the window then starts at that lap boundary and runs
until `laps` more laps are done (or `window_cap` sim seconds). So every policy is measured over the
same whole laps of the course, whatever its speed (a fixed time from the start judged a slow
mixture on the first part of the lap only). A departure puts the robot back at the start, so laps
still begin there; it counts, and the window goes on. The window starts and ends at the tick after
the lap boundary: within one 20 Hz tick of the boundary.

Measured over the window's physics steps: mean and max |cross-track error|, departures, the mean
lap time (None without a whole lap) and the sim seconds measured. value = -mean |cte| (higher is
better, as every judge of the generality suite says it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from improper_ros.core.mixture import sample
from improper_ros.core.rollout import UniformStream
from improper_ros.envs.diffdrive import TrackStats
from improper_ros.envs.diffdrive_mixing import MixedFollowersEnv
from improper_ros.experiments.robot.follower_rule import TICK_HZ

Policy = Callable[[np.ndarray], np.ndarray]  # state -> probabilities over the followers


@dataclass(frozen=True)
class LapWindow:
    warmup_laps: int = 1
    laps: int = 2
    warmup_cap: float = 90.0  # sim s
    window_cap: float = 180.0  # sim s

    def as_dict(self) -> dict[str, Any]:
        return {"kind": "laps", **asdict(self)}


def judge_laps(env: MixedFollowersEnv, policy: Policy, uniforms: UniformStream, window: LapWindow) -> dict[str, Any]:
    """Run `policy` (controllers drawn with `uniforms`) through the warm-up and the window; the window's numbers.

    The loop is the rollout's (draw m ~ policy(s), step) without a learner: run_rollout stops after a
    number of steps, and this window stops on a lap boundary.
    """
    robot = env.robot
    state = env.reset()

    def run_until(laps: int, cap_seconds: float) -> None:
        nonlocal state
        for _ in range(int(round(cap_seconds * TICK_HZ))):
            if len(robot.stats.lap_times) >= laps:
                return
            _, state, _, _ = env.step(sample(policy(state), uniforms.next()))

    run_until(window.warmup_laps, window.warmup_cap)
    robot.stats = TrackStats()
    began = robot.time
    run_until(window.laps, window.window_cap)
    stats = robot.stats
    return {"value": -stats.mean_abs_cte, "mean_abs_cte": stats.mean_abs_cte, "max_abs_cte": stats.max_abs_cte,
            "departures": stats.departures, "laps": len(stats.lap_times),
            "lap_time": float(np.mean(stats.lap_times)) if stats.lap_times else None,
            "seconds": robot.time - began}
