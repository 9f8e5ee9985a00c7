"""The BENCHMARKS.md section of bench/robot_graph_profile.py, from its JSON: per process CPU s, wake-ups and
callbacks per sim s before and after, the busiest callbacks, and messages per sim s per topic (medians over
the rounds; experiments/robot/graph_profile.py says what each number is)."""

from __future__ import annotations

import statistics
from typing import Any


def _median(values: list[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return statistics.median(known) if known else None


def summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Medians over rounds: per process, per callback label and per topic."""
    processes: dict[str, Any] = {}
    for name in runs[0]["processes"]:
        rows = [run["processes"][name] for run in runs if name in run["processes"]]
        labels = {label for row in rows for label in row["callbacks"]}
        processes[name] = {key: _median([row[key] for row in rows])
                           for key in ("cpu_per_sim_s", "wakeups_per_sim_s", "callbacks_per_sim_s", "rss_mb")}
        processes[name]["main_thread_per_sim_s"] = _median([(row.get("cpu_per_sim_s_by_thread") or {}).get("main")
                                                            for row in rows])
        processes[name]["callbacks"] = dict(sorted(
            ((label, _median([row["callbacks"].get(label, 0.0) for row in rows])) for label in labels),
            key=lambda kv: -kv[1]))
    topics = {topic: _median([run["topics"].get(topic) for run in runs]) for topic in runs[0]["topics"]}
    return {"processes": processes, "topics": topics,
            "total_cpu_per_sim_s": _median([run["total_cpu_per_sim_s"] for run in runs]),
            "sim_per_wall": _median([run["sim_per_wall"] for run in runs]),
            "machine_cpu_per_wall_s": _median([run["machine_cpu_per_wall_s"] for run in runs]),
            "recording_complete": all(run["recording_complete"] for run in runs)}


def profile_lines(data: dict[str, Any], top: int = 3) -> list[str]:
    """The BENCHMARKS.md section from the JSON of bench/robot_graph_profile.py."""
    def number(value: float | None, digits: int = 3) -> str:
        return "–" if value is None else f"{value:.{digits}f}"

    labels = [label for label in ("before", "after") if label in data["runs"]]
    summaries = {label: summary(data["runs"][label]) for label in labels}
    names = list(summaries[labels[-1]]["processes"])
    head = " | ".join(f"{label}: CPU s / sim s (main thread) | wake-ups / sim s | callbacks / sim s"
                      for label in labels)
    lines = [
        f"The robot demo's graph (recorder on, the mixer learning) at "
        f"real_time_factor {data['real_time_factor']}, {data['sim_seconds']:.0f} sim s per run, "
        f"{data['rounds']} interleaved round(s) per variant, medians; the window starts at {data['warmup']:.0f} sim s. "
        + (f"before: the nodes and config of commit {data['baseline']}; after: this tree. " if data["baseline"] else "")
        + "CPU is user + system of every thread of the process (in brackets: its main thread, the node's own "
        "loop; the rest is mostly Fast DDS's threads); wake-ups are context switches of all its threads; "
        f"5x real time on {data['cpus']} cores needs a total "
        f"well below {data['cpus']} / 5 = {data['cpus'] / 5:.1f} CPU s per sim s. The machine's 1-minute load "
        f"average was {data['load_average'][0]:.1f} at the start and {data['load_average'][1]:.1f} at the end: "
        "sim s per wall s measure the machine as much as the graph.", "",
        f"| process | {head} |", "|---|" + "---|---|---|" * len(labels),
    ]
    for name in names:
        cells = []
        for label in labels:
            row = summaries[label]["processes"].get(name, {})
            main = row.get("main_thread_per_sim_s")
            cells += [number(row.get("cpu_per_sim_s")) + ("" if main is None else f" ({main:.3f})"),
                      number(row.get("wakeups_per_sim_s"), 0),
                      number(row.get("callbacks_per_sim_s"), 0)]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append("| **total** | " + " | ".join(
        f"**{number(summaries[label]['total_cpu_per_sim_s'])}** | | " for label in labels) + "|")
    lines += ["", "| | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    lines.append("| sim s per wall s | " + " | ".join(number(summaries[lb]["sim_per_wall"], 2) for lb in labels) + " |")
    lines.append("| machine CPU s per wall s (everyone's) | " + " | ".join(
        number(summaries[lb]["machine_cpu_per_wall_s"], 2) for lb in labels) + " |")
    lines.append("| bag complete | " + " | ".join(
        "yes" if summaries[lb]["recording_complete"] else "no" for lb in labels) + " |")
    lines += ["", "Busiest callbacks per process (calls per sim s):", "",
              "| process | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for name in names:
        cells = []
        for label in labels:
            callbacks = summaries[label]["processes"].get(name, {}).get("callbacks", {})
            cells.append("; ".join(f"{lb} {count:.0f}" for lb, count in list(callbacks.items())[:top]) or "–")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    topics = sorted({t for lb in labels for t in summaries[lb]["topics"]})
    lines += ["", "Messages per sim s:", "", "| topic | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for topic in topics:
        rates = [number(summaries[lb]["topics"].get(topic), 1) for lb in labels]
        lines.append(f"| {topic} | " + " | ".join(rates) + " |")
    return lines
