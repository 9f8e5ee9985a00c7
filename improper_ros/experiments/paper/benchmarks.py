"""BENCHMARKS.md: the paper table, latency ratios, ticks/s, lock-step ROS rate, and the machine.

Each number is measured by its own tool; this module only gathers them:
- the experiment table from a `experiment paper` summary.json,
- latency ratios from the JSON `improper-ros bench latency` writes (if present),
- in-process ticks/s from bench/core_ticks_per_second.py (run here),
- the lock-step ROS loop rate from the latency JSON's per-configuration `max_loop_hz` (if present),
- the soak's missed ticks and RSS growth from bench/soak.py's JSON (if present),
- the ACIL ablation table from bench/acil_ablation.py's JSON (if present),
- the queue demo's slots/s and CPU per process per slot, before/after, from bench/demo_throughput.py's
  JSON (if present),
- the dwell's cost from bench/dwell_convergence.py's JSON (if present).
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

from improper_ros.experiments.demos.bench_targets import SOAK_MISSED_FRACTION, SOAK_RSS_GROWTH_MB, THROUGHPUT_SPEEDUP
from improper_ros.experiments.paper.ablation import ablation_lines
from improper_ros.experiments.paper.contextual_report import contextual_section
from improper_ros.experiments.paper.dwell_run import BAND
from improper_ros.experiments.paper.report import (
    CONVERGENCE_RULE,
    baseline_table,
    convergence_table,
    delay_lines,
    exp3_lines,
    falls_lines,
    path_graph_lines,
)
from improper_ros.experiments.paper.robot_benchmarks import robot_lines
from improper_ros.experiments.trials.benchmarks_section import parallel_trials_lines

NOT_MEASURED = "not measured"


def machine() -> dict[str, Any]:
    model = NOT_MEASURED
    try:
        match = re.search(r"model name\s*:\s*(.+)", Path("/proc/cpuinfo").read_text())
        model = match.group(1).strip() if match else model
    except OSError:
        pass
    return {"nproc": os.cpu_count(), "cpu": model, "python": platform.python_version(),
            "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")}


def ticks_per_second(script: Path, steps: int = 200_000) -> dict[str, float] | None:
    if not script.is_file():
        return None
    done = subprocess.run([sys.executable, str(script), "--steps", str(steps)], capture_output=True, text=True,
                          check=False)
    numbers = {name: float(v) for name, v in re.findall(r"^(nac|fixed)\b.*?([0-9.]+) ticks/s", done.stdout, re.M)}
    return numbers or None


def latency_lines(latency: dict[str, Any]) -> list[str]:
    """bench/latency.py's JSON: per-configuration p50/p99/max and flat-out loop rate, then the ratios."""
    keys = ("p50_us", "p99_us", "max_us", "max_loop_hz")
    configs = [k for k, v in latency.items() if isinstance(v, dict) and "p50_us" in v]
    lines = ["| configuration | p50 us | p99 us | max us | lock-step loop Hz | CPU us/tick | states | missed |",
             "|---|---|---|---|---|---|---|---|"]
    for name in configs:
        row = latency[name]
        cpu = f"{row['cpu_us_per_tick']:.0f}" if "cpu_us_per_tick" in row else ""
        lines.append(f"| {name} | " + " | ".join(f"{row[k]:.0f}" for k in keys)
                     + f" | {cpu} | {row.get('states', '')} | {row.get('missed', '')} |")
    ratios = latency.get("ratios", {})
    if ratios:
        lines += ["", "| ratio | p50 | p99 | max | loop Hz |", "|---|---|---|---|---|"]
        lines += [f"| {name} | " + " | ".join(f"{r[k]:.2f}" for k in keys) + " |" for name, r in ratios.items()]
    if latency.get("per_m"):
        lines += ["", "Per M (the mixer's own CPU per tick over the paced phase; ratios against the relay of the "
                  "same process load):", "",
                  "| M | mixer CPU us/tick | p50 us | p99 us | loop Hz | vs | p50 | p99 | loop Hz |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for row in latency["per_m"]:
            versus = (f"{row['relay']} | {row['p50_us_ratio']:.2f} | {row['p99_us_ratio']:.2f} | "
                      f"{row['max_loop_hz_ratio']:.2f}" if "relay" in row else "– | – | – | –")
            lines.append(f"| {row['M']} | {row['cpu_us_per_tick']:.0f} | {row['p50_us']:.0f} | {row['p99_us']:.0f} | "
                         f"{row['max_loop_hz']:.0f} | {versus} |")
    if latency.get("targets"):
        lines += ["", "| target | measured | limit | verdict |", "|---|---|---|---|"]
        for name, verdicts in latency["targets"].items():
            for key, v in verdicts.items():
                bound = ">=" if key == "max_loop_hz" else "<="
                lines.append(f"| {name} {key} | {v['ratio']:.2f}x | {bound} {v['limit']}x | "
                             f"{'met' if v['met'] else 'NOT met'} |")
    settings = latency.get("settings")
    if settings:
        lines += ["", "Settings: " + ", ".join(f"{k} {v}" for k, v in settings.items())]
    return lines


def _machine_line(m: dict[str, Any]) -> str:
    return f"nproc {m['nproc']}, {m['cpu']}, Python {m['python']}, {m['date']}"


def soak_lines(soak: dict[str, Any], flat_out_hz: float | None = None) -> list[str]:
    """bench/soak.py's JSON: missed ticks and the mixer's RSS growth against the issue's targets.

    flat_out_hz: mixer_m2's flat-out loop rate from the latency JSON, so the soak's rate can be read
    against what this machine's DDS carries (the two come from different commands and times).
    """
    missed, growth = soak["missed_fraction"], soak["rss_growth_mb"]
    headroom = [] if not flat_out_hz or "flat_out_hz" in soak else [
        "",
        f"The soak's {soak['rate_hz']:.0f} Hz is {soak['rate_hz'] / flat_out_hz:.2f}x the flat-out mixer_m2 loop "
        f"rate in the latency section ({flat_out_hz:.0f} Hz, from `make bench`, not the soak's run); near 1x "
        "the graph has no headroom left for a deadline of one period.",
    ]
    same_run = [] if "flat_out_hz" not in soak else [
        "",
        f"The rate is {soak['rate_fraction']:.2f}x the flat-out loop rate measured first in the same run "
        f"({soak['flat_out_hz']:.0f} Hz on this graph and machine); command: `{soak.get('command', 'bench/soak.py')}`"
        + (f"; the machine's 1-minute load average was {soak['load_average'][0]:.1f} at the start and "
           f"{soak['load_average'][1]:.1f} at the end ({os.cpu_count()} CPUs)." if "load_average" in soak else "."),
    ]
    return [
        f"Mixer with M=2 in lock-step at {soak['rate_hz']:.0f} Hz for {soak['minutes']:.1f} min "
        f"({soak['slots']} slots; a tick is missed when its command is later than one period).",
        *same_run,
        "",
        "| measure | value | target |",
        "|---|---|---|",
        f"| missed ticks | {soak['missed']} ({100 * missed:.3f} %) "
        f"| < {100 * SOAK_MISSED_FRACTION:.1f} % ({'met' if missed < SOAK_MISSED_FRACTION else 'NOT met'}) |",
        f"| mixer RSS growth | {growth:+.2f} MB ({soak['rss_start_mb']:.1f} -> {soak['rss_end_mb']:.1f} MB) "
        f"| < {SOAK_RSS_GROWTH_MB:.0f} MB ({'met' if growth < SOAK_RSS_GROWTH_MB else 'NOT met'}) |",
        *headroom,
    ]


def throughput_lines(throughput: dict[str, Any]) -> list[str]:
    """bench/demo_throughput.py's JSON: slots/s and CPU per process per slot, before and after."""
    labels = [k for k in ("before", "after") if k in throughput]
    lines = ["| | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels),
             "| slots/s | " + " | ".join(f"{throughput[k]['slots_per_second']:.0f}" for k in labels) + " |"]
    for name in throughput[labels[-1]]["cpu_us_per_slot"]:
        lines.append(f"| CPU us/slot: {name} | "
                     + " | ".join(f"{throughput[k]['cpu_us_per_slot'].get(name, float('nan')):.0f}" for k in labels)
                     + " |")
    lines.append("| CPU us/slot: all five | "
                 + " | ".join(f"{throughput[k]['cpu_us_per_slot_total']:.0f}" for k in labels) + " |")
    lines.append("| machine busy us/slot (other load included) | "
                 + " | ".join(f"{throughput[k]['machine_busy_us_per_slot']:.0f}" for k in labels) + " |")
    lines.append("| bag complete | " + " | ".join(str(throughput[k]["recorder_complete"]) for k in labels) + " |")
    if "speedup" in throughput:
        verdict = "met" if throughput["speedup"] >= THROUGHPUT_SPEEDUP else "NOT met"
        lines += ["", f"after/before: {throughput['speedup']:.2f}x slots/s "
                  f"(target >= {THROUGHPUT_SPEEDUP:g}x: {verdict})."]
    settings = throughput.get("settings")
    if settings:
        lines += ["", "Settings: " + ", ".join(f"{k} {v}" for k, v in settings.items())]
    return lines


def dwell_lines(dwell: dict[str, Any]) -> list[str]:
    """bench/dwell_convergence.py's JSON: hold_ticks 1 against k, over seeds."""
    def cell(stats: dict[str, Any], fmt: str) -> str:
        if stats["median"] is None:
            return f"never ({stats['missing']} seeds)"
        missing = f", {stats['missing']} never" if stats["missing"] else ""
        return (f"{format(stats['min'], fmt)}-{format(stats['max'], fmt)} "
                f"(median {format(stats['median'], fmt)}{missing})")

    settings = dwell["settings"]
    lines = [f"Two queues at (0.4, 0.4) from pi(serve0) = 0.8, in-process through MixerCore, {settings['seeds']} "
             f"seeds of {settings['ticks']:,} ticks.", "",
             f"| | first in the {BAND:g} band (tick) | in it for good (tick) | time in the band after entering "
             "| switches per tick |", "|---|---|---|---|---|"]
    for name, row in dwell.items():
        if name == "settings":
            continue
        lines.append(f"| hold_ticks: {name.rsplit('_', 1)[1]} | "
                     f"{cell(row['first_entry'], ',.0f')} | {cell(row['settled'], ',.0f')} | "
                     f"{cell(row['in_band_after_entry'], '.0%')} | {row['switches_per_tick']['median']:.3f} |")
    return lines


def write_benchmarks(out: Path, paper_summary: Path | None, latency_json: Path | None, ticks_script: Path,
                     soak_json: Path | None = None, ablation_json: Path | None = None,
                     throughput_json: Path | None = None, dwell_json: Path | None = None,
                     trials_json: Path | None = None, contextual_json: Path | None = None,
                     robot_json: Path | None = None) -> str:
    m = machine()
    lines = ["# Benchmarks", "", "Regenerated by `make bench` (`improper-ros bench --out BENCHMARKS.md`).", "",
             f"Machine: {_machine_line(m)}", ""]
    lines += ["## ACIL ablation: the robust add-ons one by one, and the paper's ACIL", ""]
    if ablation_json is not None and ablation_json.is_file():
        ablation = json.loads(ablation_json.read_text())
        lines += [f"From `{ablation_json}`, written by `{ablation.get('command', 'bench/acil_ablation.py')}`.", "",
                  *ablation_lines(ablation), ""]
    else:
        lines += [NOT_MEASURED, ""]
    lines += ["## Paper experiments (steps to the end state, default vs paper hyperparameters)", ""]
    if paper_summary is not None and paper_summary.is_file():
        summary = json.loads(paper_summary.read_text())
        cpu = f", {summary['cpu_seconds']:.0f} s CPU" if "cpu_seconds" in summary else ""
        lines += [f"From `{paper_summary}` ({summary['size']} size, {summary.get('seconds', 0):.0f} s wall time{cpu}).",
                  "", CONVERGENCE_RULE, "", *convergence_table(summary["cases"]), "",
                  "### Baselines (tail mean backlog, lower is better; chain: V(s_1), higher is better)", "",
                  *baseline_table(summary["cases"]), "", *exp3_lines(summary["cases"]), ""]
        if "delay_table" in summary:
            lines += ["### Path-graph mean packet delays", "", *delay_lines(summary["delay_table"]), "",
                      *path_graph_lines(summary["cases"], summary["delay_table"], summary.get("path4_analysis")), ""]
        if "falls_table" in summary:
            lines += ["### Cartpole falls", "", *falls_lines(summary["falls_table"]), ""]
    else:
        lines += [NOT_MEASURED, ""]
    lines += parallel_trials_lines(trials_json)
    latency = json.loads(latency_json.read_text()) if latency_json is not None and latency_json.is_file() else None
    lines += ["## Latency ratios (`improper-ros bench latency`)", ""]
    if isinstance(latency, dict) and any(isinstance(v, dict) and "p50_us" in v for v in latency.values()):
        lines += [f"From `{latency_json}`.", "", *latency_lines(latency)]
    elif latency:
        lines += [f"From `{latency_json}`.", "", "```json", json.dumps(latency, indent=1), "```"]
    else:
        lines += ["| ratio | value |", "|---|---|", f"| all | {NOT_MEASURED} |"]
    ticks = ticks_per_second(ticks_script)
    lines += ["", "## In-process ticks/s (bench/core_ticks_per_second.py)", "",
              "| loop | ticks/s |", "|---|---|"]
    lines += [f"| {k} | {v:.0f} |" for k, v in ticks.items()] if ticks else [f"| all | {NOT_MEASURED} |"]
    loops = {k: v["max_loop_hz"] for k, v in latency.items() if isinstance(v, dict) and "max_loop_hz" in v} \
        if isinstance(latency, dict) else {}
    lines += ["", "## Lock-step ROS loop rate", ""]
    lines += ([f"{k}: {v:.0f} Hz (flat out, from the latency JSON)" for k, v in loops.items()] if loops
              else [NOT_MEASURED])
    lines += ["", "## Queue demo through ROS (bench/demo_throughput.py: before = a baseline commit, its `settings` "
              "below; after = this tree; same run)", ""]
    if throughput_json is not None and throughput_json.is_file():
        lines += [f"From `{throughput_json}`.", "", *throughput_lines(json.loads(throughput_json.read_text()))]
    else:
        lines += [NOT_MEASURED]
    lines += ["", "## Soak (`make soak`: bench/soak.py; its length and rate below)", ""]
    if soak_json is not None and soak_json.is_file():
        lines += [f"From `{soak_json}`.", "", *soak_lines(json.loads(soak_json.read_text()), loops.get("mixer_m2"))]
    else:
        lines += [NOT_MEASURED]
    lines += ["", "## Dwell (`bench/dwell_convergence.py`: hold_ticks 1 against 10)", ""]
    if dwell_json is not None and dwell_json.is_file():
        lines += [f"From `{dwell_json}`.", "", *dwell_lines(json.loads(dwell_json.read_text()))]
    else:
        lines += [NOT_MEASURED]
    if contextual_json is not None and contextual_json.is_file():
        lines += contextual_section(contextual_json)
    if robot_json is not None and robot_json.is_file():
        lines += ["", "## Robot: three path followers mixed (`bench/robot_mixture.py`)", "", f"From `{robot_json}`.",
                  "", *robot_lines(json.loads(robot_json.read_text()))]
    lines += [""]
    text = "\n".join(lines)
    out.write_text(text)
    return text
