"""The BENCHMARKS.md section of bench/robot_transparency.py: each follower alone against the same follower
behind a one-hot mixture over ROS, per forwarding mode, from its JSON."""

from __future__ import annotations

from typing import Any

RELATIVE, ABSOLUTE = 0.10, 0.005  # the bound: within 10 % or 0.005 m, whichever allows more


def transparency_lines(data: dict[str, Any]) -> list[str]:
    """The section below its heading, from a JSON file bench/robot_transparency.py wrote."""
    modes = data["forwarding"]
    lines = [
        f"Each follower alone (its command remapped onto cmd_vel) against the "
        f"same follower behind a one-hot fixed mixture over ROS, real_time_factor {data['real_time_factor']}, "
        f"mean |cte| of every odom message in [{data['warmup']}, {data['warmup'] + data['window']}) sim s after "
        f"the robot starts moving, measured by a listener from odom and the course. Transparent: within "
        f"{RELATIVE:.0%} of the follower alone or {ABSOLUTE} m, whichever allows more.", "",
        "| course | follower | alone (m) | departures | " + " | ".join(
            f"{m} (m) | departures | transparent" for m in modes) + " |",
        "|---|---|---|---|" + "---|---|---|" * len(modes),
    ]
    for row in data["rows"]:
        follower = row["follower"] + (" (leaves the track alone)" if row["alone"]["departures"] else "")
        cells = [row["course"], follower, f"{row['alone']['mean_abs_cte']:.4f}", str(row["alone"]["departures"])]
        for mode in modes:
            through = row[mode]
            cells += [f"{through['mean_abs_cte']:.4f}", str(through["departures"]),
                      "yes" if through["transparent"] else "no"]
        lines.append("| " + " | ".join(cells) + " |")
    for mode in modes:
        met = sum(row[mode]["transparent"] for row in data["rows"])
        lines += ["", f"{mode}: transparent for {met} of {len(data['rows'])} follower and course pairs."]
    if any(row["alone"]["departures"] for row in data["rows"]):
        lines += ["", "A follower that leaves the track alone is reset to the start at each departure, and its mean "
                      "|cte| is not repeatable from one run alone to the next (the DDS test runs it alone twice)."]
    return lines
