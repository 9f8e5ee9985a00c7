"""The BENCHMARKS.md section of bench/robot_learning_ros.py: the shipped robot learner through ROS beside each
follower alone and fixed mixtures measured the same way, from its JSON; and the issue's verdicts."""

from __future__ import annotations

from typing import Any

OVER_BEST_ALONE, OVER_BEST_FIXED = 0.80, 1.15  # the targets through ROS
PARITY = 0.15  # the twin parity: the ROS graph within 15 % of the twin


def _best(runs: dict[str, Any], prefix: str) -> tuple[str, dict[str, Any]]:
    """The run of `runs` whose label starts with `prefix` with the fewest departures, then the least mean |cte|."""
    return min(((label, run) for label, run in runs.items() if label.startswith(prefix)),
               key=lambda item: (item[1]["departures"], item[1]["mean_abs_cte"]))


def verdicts(result: dict[str, Any]) -> dict[str, Any]:
    """learned / best follower alone and / best fixed mixture (both measured through ROS), against the targets."""
    learned = result["learned"]["mean_abs_cte"]
    alone_label, alone = _best({k: v for k, v in result["runs"].items() if k.endswith(" alone")}, "")
    fixed_label, fixed = _best(result["runs"], "fixed")
    over_alone, over_fixed = learned / alone["mean_abs_cte"], learned / fixed["mean_abs_cte"]
    return {"best_alone": alone_label, "best_fixed": fixed_label, "over_best_alone": over_alone,
            "over_best_fixed": over_fixed,
            "meets": over_alone <= OVER_BEST_ALONE and over_fixed <= OVER_BEST_FIXED
            and result["learned"]["departures"] <= fixed["departures"]}


def learning_ros_lines(data: dict[str, Any]) -> list[str]:
    """The section below its heading, from a JSON file bench/robot_learning_ros.py wrote."""
    lines = [
        f"Every node a process, sim time at real_time_factor {data['real_time_factor']}, the mixer's seed "
        f"{data['seed']}; one run per row. Mean |cte| and departures from a listener of odom and the course: "
        f"a fixed policy over [{data['warmup']}, {data['warmup'] + data['window']}) sim s after the robot starts "
        f"moving, the learning mixer over the last {data['window']:.0f} sim s of a {data['learn_seconds']:.0f} s "
        f"run from its start. Targets: learned <= {OVER_BEST_ALONE} x the best follower alone and <= "
        f"{OVER_BEST_FIXED} x the best fixed mixture, no more departures. Twin: the in-process twin over the same "
        f"sim seconds from its start; parity: ROS within {PARITY:.0%} of it.", "",
        "| course | policy | mean abs cte (m) | max abs cte (m) | departures | sim s measured | wall s "
        "| twin (m) | twin departures | ROS / twin |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for course, result in data["courses"].items():
        rows = list(result["runs"].items())
        if "learned" in result:
            mixture = ", ".join(f"{p:.2f}" for p in result["learned"]["mixture"])
            rows.append((f"learning ({result['config']}), answer ({mixture})", result["learned"]))
        for label, run in rows:
            twin = run.get("twin")
            parity = ["–", "–", "–"] if twin is None else [
                f"{twin['mean_abs_cte']:.4f}", str(twin["departures"]),
                f"{run['mean_abs_cte'] / twin['mean_abs_cte']:.2f}"]
            lines.append(f"| {course} | {label} | {run['mean_abs_cte']:.4f} | {run['max_abs_cte']:.4f} | "
                         f"{run['departures']} | {run['sim_seconds']:.1f} | {run['wall_seconds']:.0f} | "
                         + " | ".join(parity) + " |")
    lines.append("")
    within = [(course, label) for course, result in data["courses"].items() for label, run in result["runs"].items()
              if "twin" in run and abs(run["mean_abs_cte"] / run["twin"]["mean_abs_cte"] - 1.0) <= PARITY]
    measured = sum("twin" in run for result in data["courses"].values() for run in result["runs"].values())
    lines += [f"Twin parity: {len(within)} of {measured} fixed policies within {PARITY:.0%}.", ""]
    for course, result in data["courses"].items():
        if "verdicts" not in result:
            lines.append(f"- {course}: not finished (no learning run in the file).")
            continue
        v = result["verdicts"]
        lines.append(f"- {course}: learned / best follower alone ({v['best_alone']}) {v['over_best_alone']:.3f}, "
                     f"learned / best fixed ({v['best_fixed']}) {v['over_best_fixed']:.3f}: "
                     f"{'meets' if v['meets'] else 'misses'} the issue's targets.")
    return lines
