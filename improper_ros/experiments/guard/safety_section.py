"""BENCHMARKS.md's guard-safety section, from bench/guard_safety.py's JSON."""

from __future__ import annotations

from typing import Any


def guard_safety_lines(report: dict[str, Any]) -> list[str]:
    settings = report["settings"]
    lines = [f"Two queues at (0.4, 0.4), in-process through MixerCore, guard_confidence {settings['confidence']}, "
             f"guard_window {settings['window']}, guard_period {settings['period']}, guard_segment "
             f"{settings['segment']}, reward limits [-100, 0]; {settings['trials']} trials of at most "
             f"{settings['ticks']:,} ticks each (seeds 0..{settings['trials'] - 1}); true values over "
             f"{settings['value_ticks']:,} ticks on other seeds.", "",
             "| bound | candidate | trusted (true value) | candidate (true value) | switched "
             "| ticks to switch, of those that switched (median / 90th pct / max) |", "|---|---|---|---|---|---|"]
    for row in report["results"]:
        ticks = row["ticks_to_switch"]
        when = "-" if ticks is None else f"{ticks['median']:,.0f} / {ticks['p90']:,.0f} / {ticks['max']:,.0f}"
        lines.append(f"| {row['bound']} | truly {row['scenario']} | {row['trusted']} ({row['trusted_value']:.2f}) | "
                     f"{row['candidate']} ({row['candidate_value']:.2f}) | {row['switched']} of {row['trials']} | "
                     f"{when} |")
    lines += ["", "At 0.95 a truly worse candidate may be switched in in at most 5 % of the trials. The robot twin's "
              "trials are not run yet."]
    return lines
