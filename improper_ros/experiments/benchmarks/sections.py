"""Renderers of the BENCHMARKS.md sections whose benches have no experiment folder of their own: latency and
the lock-step loop rate, in-process ticks/s, the queue demo's throughput, the soak, the dwell and the gradient check.

Each takes its bench's JSON (registry.py names the file) and returns the section's lines below its source.
"""

from __future__ import annotations

import os
from typing import Any

from improper_ros.experiments.demos.bench_targets import SOAK_MISSED_FRACTION, SOAK_RSS_GROWTH_MB, THROUGHPUT_SPEEDUP
from improper_ros.experiments.paper.dwell_run import BAND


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


def ticks_lines(ticks: dict[str, Any]) -> list[str]:
    """bench/core_ticks_per_second.py's JSON: the NAC loop's and the fixed mixture's ticks/s."""
    return ["| loop | ticks/s |", "|---|---|", *(f"| {k} | {ticks[k]:.0f} |" for k in ("nac", "fixed"))]


def loop_rate_lines(latency: dict[str, Any]) -> list[str]:
    """The latency JSON's flat-out lock-step loop rate per configuration."""
    return [f"{k}: {v['max_loop_hz']:.0f} Hz (flat out, from the latency JSON)" for k, v in latency.items()
            if isinstance(v, dict) and "max_loop_hz" in v]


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


def soak_lines(soak: dict[str, Any]) -> list[str]:
    """bench/soak.py's JSON: missed ticks and the mixer's RSS growth against the issue's targets, at a rate
    set against the flat-out rate the soak measured first."""
    missed, growth = soak["missed_fraction"], soak["rss_growth_mb"]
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
    ]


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
        if not name.startswith("hold_ticks_"):
            continue
        lines.append(f"| hold_ticks: {name.rsplit('_', 1)[1]} | "
                     f"{cell(row['first_entry'], ',.0f')} | {cell(row['settled'], ',.0f')} | "
                     f"{cell(row['in_band_after_entry'], '.0%')} | {row['switches_per_tick']['median']:.3f} |")
    return lines


def _vector(values: list[float], errors: list[float]) -> str:
    return "(" + ", ".join(f"{v:+.4f} ± {e:.4f}" for v, e in zip(values, errors, strict=True)) + ")"


def _gradient_verdict(cosine: float, target: dict[str, float] | None) -> str:
    if not target:
        return "–"
    if "at_least" in target:
        return f"{'met' if cosine >= target['at_least'] else 'NOT met'} (>= {target['at_least']:g})"
    return f"{'met' if cosine > target['above'] else 'NOT met'} (> {target['above']:g})"


def gradient_lines(data: dict[str, Any]) -> list[str]:
    """bench/gradient_check.py's JSON: per check, the frozen learner's mean update beside the finite-difference
    gradient (centred, mean ± standard error over the seeds), their cosines and the issue's target."""
    lines = [f"Seeds {', '.join(str(s) for s in data['seeds'])}. Directions in theta, centred (the part that changes "
             "the mixture); the finite differences are central ones of the mean reward after the warm-up, with the "
             "seed's controller draws common to every run (evaluate/gradient_check.py). Learners of one task share "
             "one finite-difference estimate.", "",
             "| task | mixture | learner | updates per seed | mean update | finite differences | cosine per seed | "
             "cosine of the means | target |", "|---|---|---|---|---|---|---|---|---|"]
    for check in data["checks"]:
        mixture = "(" + ", ".join(f"{p:.2f}" for p in check["mixture"]) + ")"
        cosines = ", ".join(f"{c:+.2f}" for c in check["cosines"])
        verdict = _gradient_verdict(check["cosine_of_means"], check["target"])
        lines.append(f"| {check['task']} | {mixture} | {check['label']} ({check['learner'].get('algorithm', 'auto')}) "
                     f"| {', '.join(str(n) for n in check['update_counts'])} | "
                     f"{_vector(check['update'], check['update_se'])} | "
                     f"{_vector(check['finite_difference'], check['finite_difference_se'])} | {cosines} | "
                     f"{check['cosine_of_means']:+.2f} | {verdict} |")
    return lines
