"""DIR/report.md and DIR/summary.json from the paper summary."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from improper_ros.envs import chain_mdp


def _steps(value: float | None, budget: int) -> str:
    return f"> {budget:.3g}" if value is None else f"{value:.0f}"


def convergence_table(cases: dict[str, Any]) -> list[str]:
    lines = [
        "| case | paper figure | target pi* | default: median steps (trials) | paper variant: median steps | "
        "ratio paper/default | final pi (default) | c^T default | c^T paper |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in cases.values():
        d, p = r["default"], r["paper"]
        hits = sum(h is not None for h in d["hits"])
        ratio = "n/a (default did not converge)"
        if r["speedup"] is not None:
            ratio = ("> " if r["speedup"]["lower_bound"] else "") + f"{r['speedup']['value']:.0f}x"
        lines.append(
            f"| {r['case']['name']} | {r['case']['figure']} | {_fmt(r['case']['target'])} | "
            f"{_steps(d['median_hit'], d['run_steps'] - r['after'])} ({hits}/{d['trials']} reached) | "
            f"{_steps(p['median_hit'], r['paper_budget'])} | {ratio} | {_fmt(d['final'])} | "
            f"{d['c_T']:.3f} | {p['c_T']:.3f} |"
        )
    return lines


def _fmt(values: list[float]) -> str:
    return "(" + ", ".join(f"{v:.2f}" for v in values) + ")"


def baseline_table(cases: dict[str, Any]) -> list[str]:
    lines = ["| case | score | best single | best fixed mixture (grid) | EXP3 | NAC (default) | AC (default) |",
             "|---|---|---|---|---|---|---|"]
    for r in cases.values():
        b = r.get("baselines")
        if b is None:
            continue
        lr, sd = b["learners"], b["learners_std"]
        lines.append(
            f"| {r['case']['name']} | {b['score']} | {b['best_single'][0]}: {b['best_single'][1]:.3f} | "
            f"{_fmt(b['best_fixed'][0])}: {b['best_fixed'][1]:.3f} | "
            + " | ".join(f"{lr[k]:.3f} ± {sd[k]:.3f}" for k in ("exp3", "nac", "ac")) + " |"
        )
    return lines


def delay_lines(table: dict[str, Any]) -> list[str]:
    s = table["settings"]
    lines = [f"Settings: {s['trials']} trials of {s['slots']} slots, buffer {s['buffer']}, rates 0.495, "
             f"delay by Little's law (mean backlog / 1.98), MER ties by MaxWeight unless noted.", "",
             "| controller | mean delay | std over trials | std error | paper |", "|---|---|---|---|---|"]
    for name, row in table["rows"].items():
        paper = table["paper"].get(name)
        lines.append(f"| {name} | {row['mean']:.2f} | {row['std']:.2f} | {row['stderr']:.2f} | "
                     f"{'' if paper is None else paper} |")
    return lines


def falls_lines(table: dict[str, Any]) -> list[str]:
    lines = ["| controller | mean steps upright (cap 500) | falls | paper falls (of 100) |", "|---|---|---|---|"]
    for name, row in table["rows"].items():
        label = name if name != "learned" else f"K_conv = learned {_fmt(row['probabilities'])}"
        lines.append(f"| {label} | {row['mean_steps']:.1f} | {row['falls']} of {table['setup']['trials']} | "
                     f"{table['paper'][name]} |")
    return lines


def chain_lines() -> list[str]:
    lines = ["| gamma | exact V^{K_i}(s_1) | paper's closed form | exact V^{mix}(s_1) | paper's closed form | "
             "argmax_p exact |", "|---|---|---|---|---|---|"]
    for g in (0.9, 0.99):
        lines.append(f"| {g} | {chain_mdp.exact_value((1, 0), g):.4f} | {chain_mdp.paper_value_single(g):.4f} | "
                     f"{chain_mdp.exact_value((0.5, 0.5), g):.4f} | {chain_mdp.paper_value_mixture(g):.4f} | "
                     f"{chain_mdp.best_mixture(g):.3f} |")
    return lines


def write_report(summary: dict[str, Any], out: Path) -> None:
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=float) + "\n")
    cases = summary["cases"]
    lines = [f"# Paper reproduction ({summary['size']} size)", "",
             f"Total wall time {summary.get('seconds', 0):.0f} s. One PNG per case next to this file.", "",
             "## Steps to the paper's end state (max_m |pi(m) - pi*(m)| < 0.05)", "",
             "Default = ACILConfig() / SPGEConfig.fast(); paper = ACILConfig.paper() / SPGEConfig(). "
             "For switching cases, steps count from the last switch. The paper variant's budget is 100x the "
             "default's median (capped); '> B' means it did not get there in B steps.", "",
             *convergence_table(cases), "",
             "## Baselines (same environment, first seeds)", "", *baseline_table(cases), ""]
    if "delay_table" in summary:
        lines += ["## Path-graph mean packet delays", "", *delay_lines(summary["delay_table"]), ""]
    if "falls_table" in summary:
        lines += ["## Cartpole falls", "", *falls_lines(summary["falls_table"]), ""]
    lines += ["## Chain MDP: exact values vs the appendix's closed forms", "", *chain_lines(), "",
              "## Settings and notes per case", ""]
    for r in cases.values():
        c = r["case"]
        lines.append(f"- **{c['name']}** ({c['title']}): {r['steps']} steps, {r['default']['trials']} default / "
                     f"{r['paper']['trials']} paper trials, {r['seconds']:.0f} s. {c['notes']}")
    lines += ["", "## Discrepancies with the paper", "", *DISCREPANCIES]
    (out / "report.md").write_text("\n".join(lines) + "\n")


DISCREPANCIES = [
    "- Chain MDP: the paper's K_i(left|s_j) = 1 never reaches s_10 literally; 'left' is read as the step "
    "towards s_10. Its closed forms count the reward of the 9th transition with gamma^9 (exact: gamma^8) and "
    "count the loops wrongly (1 - 0.09 gamma^2 where the exact recursion gives 1 - 0.9 gamma^2), so its numbers "
    "are lower than the exact ones; the qualitative claim (the (K1+K2)/2 mixture beats both) holds exactly.",
    "- Path-graph delays depend on horizon, buffer and MER tie-breaking, none given in the paper; the fixed "
    "schedules' ~80 is the buffer cap (two unserved queues at 80 each / 1.98), and MER with random ties is "
    "unstable (row 'mer (random ties)').",
    "- The paper variant of ACIL (alpha = 1e-4, T_c = 20, phi(s) = s) moves theta by ~1e-4 per 650 steps; the "
    "paper's axes count iterations, not steps, so it does not reach the end states within any budget here.",
    "- SPGE restarts queues empty for every rollout (s_0 ~ mu); its backlog is therefore a transient cost.",
    "- Switching cases count steps after the last switch; a paper variant that never left the uniform start can "
    "be 'within 0.05' there trivially (spge_two_queue_varying ends at (0.49, 0.49) -> pi* = (0.5, 0.5); "
    "nac_switch's pi* = (0.445, 0.555) is 0.055 from uniform). Those paper-variant numbers are not convergence.",
    "- Where the paper variant's budget hits the size's cap (quick: 1e6 steps), '> B' is below 100x the "
    "default; the full size raises the cap to 2e7.",
    "- SPGE with SPGEConfig.fast() on the 5-controller path graph does not reach pi(MER) > 0.95 within 3e5 "
    "steps (it ranks MER first but slowly).",
    "- Cartpole falls: K1/K2 fall in all trials here (paper: 38 and 46 of 100) with the cartpole module's "
    "Delta (scale 0.7, seed 11); K_conv and K_opt never fall (paper: 8 and 0).",
]
