"""The BENCHMARKS.md section of bench/robot_learner.py: per course, the shipped learner's start and end beside the
best fixed mixture (out of sample) and the best follower alone, with the issue's ratios, from its JSON."""

from __future__ import annotations

from typing import Any

TARGET_FIXED, TARGET_FOLLOWER = 1.10, 0.75  # the issue's: within 10 % of the best fixed, at most 0.75x the follower


def verdict(summary: dict[str, Any]) -> str:
    """Whether a course's medians meet the issue's three in-process targets (ratios and no more departures)."""
    met = (summary["learned_over_best_fixed"] <= TARGET_FIXED
           and summary["learned_over_best_follower"] <= TARGET_FOLLOWER
           and summary["learned_departures"] <= summary["best_fixed_departures"])
    return "meets the issue's targets" if met else "misses the issue's targets"


def _mixture(probabilities: list[float]) -> str:
    return "(" + ", ".join(f"{p:.2f}" for p in probabilities) + ")"


def learner_lines(data: dict[str, Any]) -> list[str]:
    """The section's lines: one row per course (medians over the seeds), then each seed's learned mixture."""
    first = data.get("first_seed", 0)
    lines = [f"In process, seeds {first}..{first + data['seeds'] - 1}, {data['ticks']:,} learning ticks (20 Hz) from "
             "uniform on one continuing run; every policy judged in steady state over two whole laps after a "
             "warm-up lap, on the same judging seeds; the best fixed mixture (simplex grid, step "
             f"{data['grid_step']}) picked on the other seeds. Medians over the seeds. Targets: learned / best "
             f"fixed <= {TARGET_FIXED}, learned / best follower <= {TARGET_FOLLOWER}, no more departures.", "",
             "| course | learner | start (uniform) | learned | best fixed (out of sample) | best follower alone | "
             "learned / best fixed | learned / best follower | departures learned / best fixed / follower | "
             "verdict |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for course, result in data["courses"].items():
        s = result["summary"]
        algorithm = result["settings"].get("algorithm", "nac")
        lines.append(f"| {course} | {algorithm} | {s['start_mean_abs_cte']:.4f} | {s['learned_mean_abs_cte']:.4f} | "
                     f"{s['best_fixed_mean_abs_cte']:.4f} | {s['best_follower_mean_abs_cte']:.4f} | "
                     f"{s['learned_over_best_fixed']:.3f} | {s['learned_over_best_follower']:.3f} | "
                     f"{s['learned_departures']:g} / {s['best_fixed_departures']:g} / "
                     f"{s['best_follower_departures']:g} | {verdict(s)} |")
    lines += ["", "| course | seed | learned mixture | best fixed mixture (out of sample) | run departures |",
              "|---|---|---|---|---|"]
    for course, result in data["courses"].items():
        lines += [f"| {course} | {r['seed']} | {_mixture(r['learned_mixture'])} | {_mixture(r['best_fixed_mixture'])} "
                  f"| {r['run_departures']} |" for r in result["seeds"]]
    return lines
