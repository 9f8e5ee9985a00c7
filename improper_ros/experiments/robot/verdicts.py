"""The robot's targets (issue 25, in process) read off a course's summary (experiments/generality/scoring.py).

On both courses, in the honest bench (10 seeds, steady state, best fixed chosen out of sample), the
learner's final mixture must be within WITHIN_BEST_FIXED of the best fixed mixture's mean |cte|, at
most OF_BEST_ALONE of the best follower alone's, have no more departures than the best fixed
mixture, and get within WITHIN_BEST_FIXED (and stay) within TICKS ticks.
"""

from __future__ import annotations

from typing import Any

from improper_ros.experiments.generality.scoring import steps_to

WITHIN_BEST_FIXED = 1.10
OF_BEST_ALONE = 0.75
TICKS = 20_000
CTE = "mean_abs_cte"


def robot_verdicts(summary: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Per learner: its start's and end's ratios to the best fixed mixture and the best follower alone; the verdict."""
    fixed = summary["best_fixed"]["metrics"]
    alone = summary["best_base"]["metrics"][CTE]
    verdicts = {}
    for label, row in summary["learners"].items():
        final, start = row["final_metrics"], row["start_metrics"]
        curve = [metrics[CTE] for metrics in row["curve_metrics"]]
        ticks = steps_to(row["steps"], curve, lambda cte: cte <= WITHIN_BEST_FIXED * fixed[CTE])
        verdict = {"start_over_best_fixed": start[CTE] / fixed[CTE], "over_best_fixed": final[CTE] / fixed[CTE],
                   "start_over_best_alone": start[CTE] / alone, "over_best_alone": final[CTE] / alone,
                   "departures": final["departures"], "best_fixed_departures": fixed["departures"],
                   "ticks_to_within": ticks}
        verdict["meets"] = bool(verdict["over_best_fixed"] <= WITHIN_BEST_FIXED
                                and verdict["over_best_alone"] <= OF_BEST_ALONE
                                and final["departures"] <= fixed["departures"]
                                and ticks is not None and ticks <= TICKS)
        verdicts[label] = verdict
    return verdicts
