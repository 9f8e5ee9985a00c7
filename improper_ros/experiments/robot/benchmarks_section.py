"""The BENCHMARKS.md section of bench/robot_mixture.py: per course, every policy in steady state, from its JSON."""

from __future__ import annotations

import math
from typing import Any

from improper_ros.experiments.robot.verdicts import OF_BEST_ALONE, TICKS, WITHIN_BEST_FIXED


def _number(value: float | None, digits: int = 3) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def _mixture(probabilities: list[float]) -> str:
    return "(" + ", ".join(f"{p:.2g}" for p in probabilities) + ")"


def _row(name: str, metrics: dict[str, float]) -> str:
    return (f"| {name} | {_number(metrics.get('mean_abs_cte'), 4)} | {_number(metrics.get('max_abs_cte'))} | "
            f"{_number(metrics.get('departures'), 1)} | {_number(metrics.get('lap_time'), 1)} |")


def robot_lines(data: dict[str, Any]) -> list[str]:
    specs = "; ".join(f"`{s['label']}` = `{s['spec']}` (settings {s['settings'] or 'the defaults'})"
                      for s in data["learners"])
    lines = [f"In process (the twin of the ROS graph: 30 Hz followers, 20 Hz ticks, "
             f"zero-order holds), {data['seeds']} seeds, on {data['where']}, {data['seconds'] / 60:.0f} min wall. "
             f"Learners: {specs}. Every policy is judged in steady state: after a warm-up lap, over the next whole "
             "laps (the judge is experiments/robot/steady_state.py), on the judging seed of each seed; medians over "
             "the seeds. The best fixed mixture (simplex grid plus uniform) and the best follower alone are picked, "
             "for each seed, on the other seeds (leave one out: fewest departures, then mean |cte|); the in-sample "
             "pick (each seed's best on its own draws, as this bench used to pick) is shown beside it. A learner "
             "is shown at its start and at its end.", ""]
    for course, result in data["courses"].items():
        summary = result["summary"]
        window = result["judge"]
        picked = ", ".join(f"{f['name']} (lookahead {f['lookahead']} m, {f['speed']} m/s)"
                           for f in result["rule"]["followers"])
        picks = " / ".join(sorted({_mixture(p) for p in summary["best_fixed_picks"]}))
        lines += [f"### {course}", "", f"Followers (the rule's picks): {picked}. Window: {window['warmup_laps']} "
                  f"warm-up lap(s), then {window['laps']} laps (caps {window['warmup_cap']:.0f} s and "
                  f"{window['window_cap']:.0f} s).", "",
                  "| policy | mean abs cte (m) | max abs cte (m) | departures | lap time (s) |",
                  "|---|---|---|---|---|"]
        for index, label in enumerate(result["labels"]):
            lines.append(_row(f"{label} alone", summary["base"][str(index)]["metrics"]))
        lines.append(_row("best follower alone (out of sample)", summary["best_base"]["metrics"]))
        if summary["uniform"] is not None:
            lines.append(_row("uniform", summary["uniform"]["metrics"]))
        lines.append(_row(f"best fixed, out of sample {picks}", summary["best_fixed"]["metrics"]))
        lines.append(_row("best fixed, in sample (flatters)", summary["best_fixed_in_sample"]["metrics"]))
        for label, row in summary["learners"].items():
            lines.append(_row(f"`{label}` start", row["start_metrics"]))
            lines.append(_row(f"`{label}` end ({row['steps'][-1]:,} ticks)", row["final_metrics"]))
        lines += [""]
        for label, v in result["verdicts"].items():
            held = v["ticks_to_within"]
            ticks = "never held to the end" if held is None else f"from tick {held:,} on"
            lines.append(f"`{label}`: end / best fixed {_number(v['over_best_fixed'])} (start "
                         f"{_number(v['start_over_best_fixed'])}; target <= {WITHIN_BEST_FIXED:g}), end / best "
                         f"follower alone {_number(v['over_best_alone'])} "
                         f"(start {_number(v['start_over_best_alone'])}; "
                         f"target <= {OF_BEST_ALONE:g}), departures {_number(v['departures'], 1)} against the best "
                         f"fixed mixture's {_number(v['best_fixed_departures'], 1)}, within {WITHIN_BEST_FIXED:g}x of "
                         f"the best fixed {ticks} (target: by tick {TICKS:,}): "
                         f"{'meets' if v['meets'] else 'misses'} the issue's targets.")
        lines += [""]
    return lines
