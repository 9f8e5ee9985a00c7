"""The rule that picks the robot's three base controllers on a course (as delta_rule.py does for the cartpole).

Every candidate is a pure-pursuit follower held alone for RULE_SECONDS of sim time on the course,
through the in-process twin of the ROS graph (envs/diffdrive_mixing.py: 30 Hz controller, 20 Hz
ticks). For each speed of SPEED_LADDER in turn, walk LOOKAHEAD_LADDER; `best` is the lookahead with
the least mean |cross-track error| among those that stay on the track, and a lookahead is bad when
it leaves the track or its mean |cross-track error| is at least CUT_DISTANCE. (A first version
asked for CUT_FACTOR times the best one's; on these courses the best pure pursuit is within a few
millimetres, so 5x of it was still an 8 mm follower that no mixture could beat by a third.)
At the first speed where both exist, pick:

- short ("oscillates at speed"): the longest bad lookahead shorter than the best one;
- long ("cuts the corners"): the shortest lookahead longer than the best one that is bad but stays
  on the track;
- careful ("loses time"): the long lookahead at half the speed.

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

# from 0.1 m: with the chosen follower's commands forwarded as they arrive (30 Hz), every lookahead from
# 0.2 m follows the rounded rectangle within a millimetre at 1.5 and 2.0 m/s; 0.1 m at 2.0 m/s oscillates
LOOKAHEAD_LADDER = tuple(round(float(x), 2) for x in np.arange(0.1, 2.61, 0.1))
SPEED_LADDER = (1.5, 2.0)  # m/s
CUT_DISTANCE = 0.05  # m of mean |cross-track error|: a follower that visibly cuts the corners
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


def run_alone(spec: FollowerSpec, course: str, seconds: float = RULE_SECONDS, course_file: str = "") -> FollowerRun:
    """One follower held for `seconds` of sim time from the start of `course` (or the course in
    `course_file`; deterministic)."""
    env = MixedFollowersEnv([spec], DiffDriveConfig(course=course, course_file=course_file))
    try:
        for _ in range(int(round(seconds * TICK_HZ))):
            env.step(0)
        stats = env.robot.stats
        return FollowerRun(stats.mean_abs_cte, stats.max_abs_cte, stats.departures, tuple(stats.lap_times))
    finally:
        env.close()


def pick_followers(course: str, progress: bool = False, course_file: str = "") -> dict[str, Any]:
    """The rule's three FollowerSpecs for `course` (or the course in `course_file`, then named by it)
    as dicts, and the ladders' numbers it read."""
    ladders = {}
    for speed in SPEED_LADDER:
        runs = {}
        for lookahead in tqdm(LOOKAHEAD_LADDER, desc=f"follower rule ({course}, {speed} m/s)",
                              disable=not progress, leave=False):
            runs[lookahead] = run_alone(FollowerSpec("candidate", "pure_pursuit", speed, lookahead), course,
                                        course_file=course_file)
        ladders[str(speed)] = {str(lookahead): run.as_dict() for lookahead, run in runs.items()}
        staying = {lookahead: run for lookahead, run in runs.items() if run.departures == 0}
        if not staying:
            continue
        best = min(staying, key=lambda lookahead: staying[lookahead].mean_abs_cte)
        limit = CUT_DISTANCE
        short = [lookahead for lookahead, run in runs.items()
                 if lookahead < best and (run.departures > 0 or run.mean_abs_cte >= limit)]
        long = [lookahead for lookahead, run in staying.items() if lookahead > best and run.mean_abs_cte >= limit]
        if short and long:
            specs = [
                FollowerSpec("short_lookahead", "pure_pursuit", speed, max(short)),
                FollowerSpec("long_lookahead", "pure_pursuit", speed, min(long)),
                FollowerSpec("careful", "pure_pursuit", speed / 2.0, min(long)),
            ]
            return {"course": course, "followers": [spec.as_dict() for spec in specs], "speed": speed,
                    "best_lookahead": best, "ladders": ladders, "rule": _rule()}
    raise ValueError(f"on {course} no speed of {SPEED_LADDER} has a bad lookahead on both sides of the best")


def _rule() -> dict[str, Any]:
    return {"lookahead_ladder": list(LOOKAHEAD_LADDER), "speed_ladder": list(SPEED_LADDER),
            "cut_distance": CUT_DISTANCE, "seconds": RULE_SECONDS}


def specs_from(picked: dict[str, Any]) -> list[FollowerSpec]:
    return [FollowerSpec(**follower) for follower in picked["followers"]]
