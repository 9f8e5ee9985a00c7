"""The rule that picks the robot's three base controllers on a course (as delta_rule.py does for the cartpole).

Every candidate is a pure-pursuit follower held alone for RULE_SECONDS of sim time on the course,
through the in-process twin of the ROS graph (envs/diffdrive_mixing.py: 30 Hz controller, 20 Hz
ticks). Walk LOOKAHEAD_LADDER at FAST_SPEED and pick:

- short ("oscillates at speed"): the longest lookahead that leaves the track at FAST_SPEED, the
  edge of the gain that the delays of the loop make unstable;
- long ("cuts the corners"): the shortest lookahead longer than the best one on the ladder whose
  mean |cross-track error| is at least CUT_FACTOR times the best one's;
- careful ("loses time"): the long lookahead at SLOW_SPEED.

No candidate is tuned to the mixture: the rule reads only each follower's own run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from tqdm import tqdm

from improper_ros.envs.diffdrive import DiffDriveConfig
from improper_ros.envs.diffdrive_mixing import MixedFollowersEnv
from improper_ros.policies.path_followers import FollowerSpec

LOOKAHEAD_LADDER = tuple(round(x, 2) for x in np.arange(0.2, 3.01, 0.1))
FAST_SPEED = 1.5  # m/s
SLOW_SPEED = 0.75  # m/s
CUT_FACTOR = 5.0
RULE_SECONDS = 30.0
TICK_HZ = 20.0


@dataclass(frozen=True)
class FollowerRun:
    mean_abs_cte: float
    max_abs_cte: float
    departures: int
    lap_times: tuple[float, ...]

    def as_dict(self) -> dict[str, Any]:
        return {"mean_abs_cte": self.mean_abs_cte, "max_abs_cte": self.max_abs_cte,
                "departures": self.departures, "lap_times": list(self.lap_times)}


def run_alone(spec: FollowerSpec, course: str, seconds: float = RULE_SECONDS) -> FollowerRun:
    """One follower held for `seconds` of sim time from the start of `course` (deterministic)."""
    env = MixedFollowersEnv([spec], DiffDriveConfig(course=course))
    try:
        for _ in range(int(round(seconds * TICK_HZ))):
            env.step(0)
        stats = env.robot.stats
        return FollowerRun(stats.mean_abs_cte, stats.max_abs_cte, stats.departures, tuple(stats.lap_times))
    finally:
        env.close()


def pick_followers(course: str, progress: bool = False) -> dict[str, Any]:
    """The rule's three FollowerSpecs for `course` (as dicts) and the ladder's numbers it read."""
    runs = {}
    for lookahead in tqdm(LOOKAHEAD_LADDER, desc=f"follower rule ({course})", disable=not progress, leave=False):
        runs[lookahead] = run_alone(FollowerSpec("candidate", "pure_pursuit", FAST_SPEED, lookahead), course)
    staying = {lookahead: run for lookahead, run in runs.items() if run.departures == 0}
    if not staying:
        raise ValueError(f"on {course} every lookahead of the ladder leaves the track")
    best = min(staying, key=lambda lookahead: staying[lookahead].mean_abs_cte)
    departing = [lookahead for lookahead, run in runs.items() if run.departures > 0 and lookahead < best]
    if not departing:
        raise ValueError(f"on {course} no lookahead shorter than the best ({best} m) leaves the track")
    cutting = [lookahead for lookahead, run in staying.items()
               if lookahead > best and run.mean_abs_cte >= CUT_FACTOR * staying[best].mean_abs_cte]
    if not cutting:
        raise ValueError(f"on {course} no lookahead cuts {CUT_FACTOR}x worse than the best ({best} m)")
    short, long = max(departing), min(cutting)
    specs = [
        FollowerSpec("short_lookahead", "pure_pursuit", FAST_SPEED, short),
        FollowerSpec("long_lookahead", "pure_pursuit", FAST_SPEED, long),
        FollowerSpec("careful", "pure_pursuit", SLOW_SPEED, long),
    ]
    return {
        "course": course,
        "followers": [spec.as_dict() for spec in specs],
        "best_lookahead": best,
        "ladder": {str(lookahead): run.as_dict() for lookahead, run in runs.items()},
        "rule": {"lookahead_ladder": list(LOOKAHEAD_LADDER), "fast_speed": FAST_SPEED, "slow_speed": SLOW_SPEED,
                 "cut_factor": CUT_FACTOR, "seconds": RULE_SECONDS},
    }


def specs_from(picked: dict[str, Any]) -> list[FollowerSpec]:
    return [FollowerSpec(**follower) for follower in picked["followers"]]
