"""The BENCHMARKS.md section of bench/robot_mixture.py: the robot's five policies per course, from its JSON."""

from __future__ import annotations

import math
from typing import Any

TARGET_BASE, TARGET_FIXED = 0.67, 1.10
ROWS = ("short_lookahead", "long_lookahead", "careful", "best_base", "uniform", "best_fixed", "learned")


def robot_lines(data: dict[str, Any]) -> list[str]:
    def number(value: float, digits: int = 3) -> str:
        return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"

    lines = [f"Written by `{data['command']}`: in process (the twin of the ROS graph: 30 Hz followers, 20 Hz ticks, "
             f"zero-order holds), {data['seeds']} seeds, {data['ticks']} learning ticks of NAC (robust defaults), "
             f"each policy held {data['eval_seconds']:.0f} sim s, grid step {data['grid_step']}. "
             "Medians over the seeds; best base and best fixed are chosen per seed by mean |cte| among those with "
             "the fewest departures.", ""]
    for course, result in data["courses"].items():
        picked = ", ".join(f"{f['name']} (lookahead {f['lookahead']} m, {f['speed']} m/s)"
                           for f in result["rule"]["followers"])
        ratio_base, ratio_fixed = result["learned_over_best_base"], result["learned_over_best_fixed"]
        summary = result["summary"]
        more_departures = summary["learned"]["departures"] > summary["best_base"]["departures"]
        verdict = ("meets" if ratio_base <= TARGET_BASE and ratio_fixed <= TARGET_FIXED and not more_departures
                   else "misses")
        lines += [f"### {course}", "", f"Followers (the rule's picks): {picked}.", "",
                  "| policy | mean abs cte (m) | max abs cte (m) | departures | lap time (s) |",
                  "|---|---|---|---|---|"]
        for name in ROWS:
            row = summary[name]
            lines.append(f"| {name} | {number(row['mean_abs_cte'])} | {number(row['max_abs_cte'])} | "
                         f"{number(row['departures'], 1)} | {number(row['mean_lap_time'], 1)} |")
        fixed_over_base = summary["best_fixed"]["mean_abs_cte"] / summary["best_base"]["mean_abs_cte"]
        lines += ["", f"best fixed / best base {fixed_over_base:.3f}: a fixed mixture of the followers "
                  f"{'beats' if fixed_over_base < 1.0 else 'does not beat'} the best of them alone.",
                  "", f"learned / best base {ratio_base:.3f} (target <= {TARGET_BASE}), learned / best fixed "
                  f"{ratio_fixed:.3f} (target <= {TARGET_FIXED}): {verdict} the issue's targets.", ""]
    return lines
