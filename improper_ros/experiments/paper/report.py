"""DIR/report.md and DIR/summary.json from the paper summary."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from improper_ros.core.spge import PAPER_CARTPOLE_GRADIENT_NORM, SPGEConfig
from improper_ros.envs import chain_mdp
from improper_ros.evaluate.convergence import LATE, TOLERANCE, format_steps
from improper_ros.experiments.paper.cases import SPEEDUP, two_queue_target


def _ratio(speedup: dict[str, Any] | None) -> str:
    if speedup is None:
        return "n/a (default did not converge)"
    return (">= " if speedup["lower_bound"] else "") + f"{speedup['value']:.0f}x"


def convergence_table(cases: dict[str, Any]) -> list[str]:
    """One row per case and phase (switching cases have one per rate phase)."""
    lines = [
        "| case | paper figure | phase (rates) | target pi* | default: median steps (trials reached) | "
        "paper variant: start, median steps | ratio paper/default | final pi (default) | c^T default | "
        "c^T paper |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in cases.values():
        d = r["default"]
        for ph in r["phases"]:
            mine, theirs = ph["default"], ph["paper"]
            reached = sum(h is not None for h in mine["hits"])
            inside = f", {mine['started_inside']} started inside" if mine["started_inside"] else ""
            rates = "(" + ", ".join(f"{v:g}" for v in ph["rates"]) + ")"  # 0.495 must not print as 0.49
            phase = f"{ph['index'] + 1}/{len(r['phases'])} {rates}" if ph["rates"] else "1/1"
            start = _fmt(ph["paper_start"]) if ph["paper_start"] else "case start"
            steps = format_steps(mine["median_hit"], ph["end"] - ph["start"])
            lines.append(
                f"| {r['case']['name']} | {r['case']['figure']} | {phase} | {_fmt(ph['target'])} | "
                f"{steps} ({reached}/{len(mine['hits'])}{inside}) | "
                f"{start}, {format_steps(theirs['median_hit'], ph['paper_budget'])} | {_ratio(ph['speedup'])} | "
                f"{_fmt(d['final'])} | {d['c_T']:.3f} | {r['paper']['c_T']:.3f} |"
            )
    return lines


CONVERGENCE_RULE = (
    f"Steps to pi* count from the start of each rate phase (the switch) until max_m |pi(m) - pi*(m)| < {TOLERANCE:g} "
    "holds from a checkpoint to the phase's end (evaluate.convergence.enter_and_hold: enter the band and stay "
    f"in it, before the next switch or the end of the run); an entry in the phase's last {LATE:.0%}, or a run "
    "already inside the band at the phase's start, is not credited. Default = the robust variant (core.acil_variants) "
    "/ SPGEConfig.fast() over the case's "
    "whole schedule. Paper = variant paper (Alg. 2-3 exactly) / SPGEConfig(), run phase by phase as a "
    "stationary run with that phase's rates, started at the previous phase's pi* (a perfect tracker's state at "
    f"the switch; phase 1: the case's start), with a budget of {SPEEDUP}x the default's median for that phase, so "
    f"'> B' proves >= {SPEEDUP}x ('>= Nx' in the ratio column). Where the default did not converge, the paper variant "
    "gets the same phase length and no ratio is claimed. The paper variant of the cartpole cases runs on a "
    "batched numpy copy of the pybullet dynamics and of the sequential SPGE (experiments/paper/batched.py; "
    "tested equal to the sequential run on the same random streams)."
)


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


def exp3_lines(cases: dict[str, Any]) -> list[str]:
    """The must-show comparison: EXP3 vs ACIL (NAC, AC) on tail backlog where a strict mixture is optimal."""
    out = []
    for name in ("nac_equal_rates", "nac_unequal_rates", "nac_switch"):
        b = cases.get(name, {}).get("baselines")
        if b is None:
            continue
        lr = b["learners"]
        worse = lr["exp3"] > max(lr["nac"], lr["ac"])
        why = (" EXP3 competes with the best single controller (bandit regret), and every single controller "
               "leaves one queue unserved, so it cannot reach the stabilising mixture." if worse else
               " This run contradicts the expected reason (EXP3 competes only with the best single controller): "
               "look at this case's runs before trusting either learner here.")
        out.append(f"- {name}: EXP3 tail backlog {lr['exp3']:.2f} vs NAC {lr['nac']:.2f} / AC {lr['ac']:.2f} "
                   f"(best fixed mixture {b['best_fixed'][1]:.2f}): EXP3 is {'worse' if worse else 'NOT worse'}."
                   + why)
    return out


def path_graph_lines(cases: dict[str, Any], delays: dict[str, Any] | None,
                     analysis: dict[str, Any] | None = None) -> list[str]:
    """What SPGE did on the path graph, trial by trial, and the MER/MW gap it has to detect (all from data)."""
    r = cases.get("spge_path4")
    if r is None:
        return []
    names = r["case"]["controllers"]
    mer, mw = names.index("mer"), names.index("max_weight")
    hits = r["phases"][0]["default"]["hits"]
    finals = r["default"]["finals"]
    ends = "; ".join(f"{_fmt(f)} (reached: {h if h is not None else 'no'})" for f, h in zip(finals, hits, strict=True))
    reached = sum(h is not None for h in hits)
    stuck = [f for f, h in zip(finals, hits, strict=True) if h is None]
    lines = [f"- spge_path4 (tuned SPGE, {r['steps']} steps): end state per trial ({', '.join(names)}): {ends}. "
             f"{reached} of {len(hits)} trials enter and hold pi(MER) within {TOLERANCE:g} of 1"
             + ("." if not stuck else "; the others end at pi(MER) "
                + ", ".join(f"{f[mer]:.2f}" for f in stuck) + " and pi(MW) " + ", ".join(f"{f[mw]:.2f}" for f in stuck)
                + ".")]
    if delays is not None:
        rows, paper = delays["rows"], delays["paper"]
        gap = (rows["max_weight"]["mean"] - rows["mer"]["mean"]) / rows["max_weight"]["mean"]
        paper_gap = (paper["max_weight"] - paper["mer"]) / paper["max_weight"]
        lines.append(f"- Delays here: MER {rows['mer']['mean']:.2f} vs MaxWeight {rows['max_weight']['mean']:.2f} "
                     f"(std error {rows['mer']['stderr']:.2f}), a {100 * gap:.0f} % gap; the paper's: "
                     f"{100 * paper_gap:.0f} %.")
    if analysis is not None:
        lines.append(_path4_analysis_line(analysis, stuck))
    return lines


def _path4_analysis_line(analysis: dict[str, Any], stuck: list[Any]) -> str:
    """The paired MER/MW rollouts; each explanation only where this run's numbers support it."""
    m, low, p_low = analysis["mer"], analysis["low_mer"], analysis["p_low"]
    line = (f"- MER vs MaxWeight in {analysis['pairs']} paired rollouts of {analysis['rollout_length']} steps "
            f"(gamma {analysis['discount']:g}) from empty queues, on the same arrivals and draws: MER's discounted "
            f"return beats MW's by {m['mean']:.0f} +- {m['stderr']:.0f}; paired std {m['paired_std']:.0f}, unpaired "
            f"std {m['unpaired_std']:.0f}")
    line += (", which is why the default variant pairs each antithetic rollout with common random numbers."
             if m["paired_std"] < m["unpaired_std"] else ": here pairing does not reduce the spread.")
    line += f" pi(MER) = {p_low:g} (the rest MW) gains {low['mean']:.0f} +- {low['stderr']:.0f} over MW alone"
    if low["mean"] < p_low * m["mean"]:  # less than its linear share: flat near the MaxWeight corner
        line += (f", less than its linear share ({p_low * m['mean']:.0f}): near the MaxWeight corner the return "
                 "is nearly flat in pi(MER)")
        line += (", so a trial that drifts there gets little gradient towards MER (as the trials above that did "
                 "not reach MER)." if stuck else "; every trial above reached MER all the same.")
    else:
        line += f", at least its linear share ({p_low * m['mean']:.0f}): the return is not flat near MaxWeight."
    return line


def delay_lines(table: dict[str, Any]) -> list[str]:
    s = table["settings"]
    rates = ", ".join(f"{r:g}" for r in s["rates"])
    lines = [f"Settings: {s['trials']} trials of {s['slots']} slots, buffer {s['buffer']}, rates ({rates}), "
             f"delay by Little's law (mean backlog / {sum(s['rates']):g}), MER ties by MaxWeight unless noted.", "",
             "| controller | mean delay | std over trials | std error | paper |", "|---|---|---|---|---|"]
    for name, row in table["rows"].items():
        paper = table["paper"].get(name)
        lines.append(f"| {name} | {row['mean']:.2f} | {row['std']:.2f} | {row['stderr']:.2f} | "
                     f"{'' if paper is None else paper} |")
    return lines


def falls_lines(table: dict[str, Any]) -> list[str]:
    """Both operating points' tables, the paper's values, and the delta rule's search if it ran."""
    lines: list[str] = []
    for title, experiment in (("Paper's operating point", table), ("Harsh Delta", table.get("harsh"))):
        if experiment is not None:
            lines += [f"**{title}.** {_falls_setup(experiment)}", "", *_falls_rows(experiment), ""]
    paper = table.get("paper_values")
    if paper:
        lines += ["**The paper's values** (its appendix table; K_conv is the mixture its SPGE learned, "
                  "K_opt's row is its text).", "",
                  "| controller | mean rounds upright (cap 500) | falls of 100 |", "|---|---|---|"]
        for name, row in paper.items():
            label = f"K_conv {_fmt(row['probabilities'])}" if name == "learned" else _CONTROLLER_LABELS[name]
            mean = "not given" if row["mean_steps"] is None else row["mean_steps"]
            lines.append(f"| {label} | {mean} | {row['falls']} |")
        lines.append("")
    if "delta_search" in table:
        lines += _delta_search_lines(table["delta_search"])
    return lines


_CONTROLLER_LABELS = {"K1": "K1 = K_opt + Delta", "K2": "K2 = K_opt - Delta", "K_opt": "K_opt"}


def _falls_setup(experiment: dict[str, Any]) -> str:
    setup, learning = experiment["setup"], experiment["learning"]
    form = setup.get("perturbation", "relative")  # summaries written before the paper point were relative
    delta = f"Delta {form}, scale {setup['perturbation_scale']:g}, seed {setup['perturbation_seed']}"
    if form == "absolute":
        ratio = setup["perturbation_scale"] / setup["paper_delta_std"]
        delta += f" (entries' std {ratio:g}x the paper's {setup['paper_delta_std']:g})"
    rollout = ""
    if "spge_rollout_length" in learning:
        fast = SPGEConfig.fast().rollout_length
        lt = learning["spge_rollout_length"]
        rollout = f" (lt {lt})" if lt == fast else f" (lt {lt}; deviation: SPGEConfig.fast() has lt {fast})"
    return (f"{delta}; {setup['trials']} trials of at most {setup['max_steps']} steps; the mixture learned by "
            f"{learning['algorithm']}{rollout} from pi(K1) = {setup['initial_probability_K1']:g} in "
            f"{learning['steps']} steps ({learning['episodes']} episodes).")


def _falls_rows(experiment: dict[str, Any]) -> list[str]:
    trials = experiment["setup"]["trials"]
    lines = [f"| controller | mean steps upright (cap {experiment['setup']['max_steps']}) | falls |", "|---|---|---|"]
    for name, row in experiment["rows"].items():
        label = f"learned {_fmt(row['probabilities'])}" if name == "learned" else _CONTROLLER_LABELS[name]
        lines.append(f"| {label} | {row['mean_steps']:.1f} | {row['falls']} of {trials} |")
    return lines


def _delta_search_lines(search: dict[str, Any]) -> list[str]:
    rule = search["rule"]
    low, high = rule["falls_band"]
    lines = [f"**The rule that picked the paper point's Delta**, rerun here on the batched dynamics: the first std "
             f"of {', '.join(f'{s:g}' for s in rule['std_ladder'])} with a seed in 0..{rule['seeds_per_std'] - 1} "
             f"whose K1 and K2 both fall in {low}-{high} of {rule['trials']} starts; its first such seed.", "",
             "| std | seeds tried | K1 in the band | pick |", "|---|---|---|---|"]
    for rung in search["rungs"]:
        pick = "-" if rung["pick"] is None else rung["pick"]
        lines.append(f"| {rung['std']:g} | {rung['seeds_tried']} | {rung['k1_in_band']} | {pick} |")
    pick = search["pick"]
    if pick is None:
        lines.append("\nNo std on the ladder has a qualifying seed.")
    else:
        falls = search["falls"]
        lines += ["", f"Pick: std {pick['scale']:g}, seed {pick['seed']}: K1 falls {falls['K1']}, K2 {falls['K2']} "
                      f"times (mean steps {falls['K1_mean_steps']:.1f}, {falls['K2_mean_steps']:.1f})."]
    return [*lines, ""]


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
             f"Total wall time {summary.get('seconds', 0):.0f} s ({summary.get('cpu_seconds', 0):.0f} s CPU). "
             "One PNG per case next to this file.", "",
             f"## Steps to the paper's end state (max_m |pi(m) - pi*(m)| < {TOLERANCE:g})", "",
             CONVERGENCE_RULE, "",
             *convergence_table(cases), "",
             "## Baselines (same environment, first seeds)", "", *baseline_table(cases), "", *exp3_lines(cases), ""]
    if "delay_table" in summary:
        lines += ["## Path-graph mean packet delays", "", *delay_lines(summary["delay_table"]), ""]
    if "falls_table" in summary:
        lines += ["## Cartpole falls", "", *falls_lines(summary["falls_table"]), ""]
    lines += ["## Chain MDP: exact values vs the appendix's closed forms", "", *chain_lines(), "",
              "## Settings and notes per case", ""]
    for r in cases.values():
        c = r["case"]
        lines.append(f"- **{c['name']}** ({c['title']}): {r['steps']} steps, {r['default']['trials']} default / "
                     f"{r['paper']['trials']} paper trials, {r['seconds']:.0f} s. {c['notes']}.{_tuning(c['extra'])}")
    lines += ["", "## Discrepancies with the paper", "", *discrepancy_lines(summary),
              *path_graph_lines(cases, summary.get("delay_table"), summary.get("path4_analysis")),
              "- Paper-variant final mixtures (last phase): " + "; ".join(
                  f"{r['case']['name']} {_fmt(r['paper']['final'])}" for r in cases.values())]
    (out / "report.md").write_text("\n".join(lines) + "\n")


def _tuning(extra: dict[str, Any]) -> str:
    """A case's own settings, as the case declares them (experiments/paper/cases.py)."""
    parts = []
    if extra.get("spge"):
        parts.append("SPGE " + ", ".join(f"{k} {v}" for k, v in extra["spge"].items()) + " (SPGEConfig.fast() "
                     "otherwise)")
    if extra.get("acil"):
        parts.append("ACIL " + ", ".join(f"{k} {v}" for k, v in extra["acil"].items()) + " (robust otherwise)")
    if extra.get("crn"):
        parts.append("common random numbers in antithetic pairs")
    if extra.get("paper_cap"):
        parts.append(f"paper-variant budget capped at {extra['paper_cap']:.3g} steps")
    return (" Tuned for this case, default variant: " + "; ".join(parts) + ".") if parts else ""


def discrepancy_lines(summary: dict[str, Any]) -> list[str]:
    """Where this reproduction and the paper part, each sentence's numbers from the run or the configs."""
    paper_spge = SPGEConfig()
    steps_per_update = paper_spge.runs * paper_spge.rollouts * (paper_spge.rollout_length + 1)
    move = paper_spge.learning_rate * PAPER_CARTPOLE_GRADIENT_NORM  # eta x the paper's 10 / ||GradValue||
    lines = [
        "- Chain MDP: the paper's K_i(left|s_j) = 1 never reaches s_10 literally; 'left' is read as the step "
        "towards s_10. Its closed forms count the reward of the 9th transition with gamma^9 (exact: gamma^8) and "
        "count the loops as 1 - 0.09 gamma^2 where the exact recursion gives 1 - 0.9 gamma^2, so its numbers "
        "are lower than the exact ones; the qualitative claim (the (K1+K2)/2 mixture beats both) holds exactly.",
    ]
    delays = summary.get("delay_table")
    if delays is not None:
        s = delays["settings"]
        cap = 2 * s["buffer"] / sum(s["rates"])
        lines.append(f"- Path-graph delays depend on horizon, buffer and MER tie-breaking, none given in the paper; "
                     f"a fixed schedule leaves two queues unserved, which fill to the buffer: 2 x {s['buffer']} / "
                     f"{sum(s['rates']):g} = {cap:.1f}; MER with random ties is unstable (row 'mer (random ties)').")
    lines += [
        "- The paper's ACIL settings (variant paper) on the queue cases: see the convergence table's paper column "
        "and BENCHMARKS.md's ablation, which also has the paper variant with phi(s) = s; the paper's axes count "
        "iterations, not steps.",
        f"- SPGE's paper variant moves theta by exactly eta x 10 = {move:g} per update of {paper_spge.runs} x "
        f"{paper_spge.rollouts} rollouts of <= {paper_spge.rollout_length + 1} steps ({steps_per_update} steps "
        "when no pole falls), so a target a distance d away in theta needs at least d / "
        f"{move:g} x {steps_per_update} steps even with exact gradients.",
        "- SPGE restarts queues empty for every rollout (s_0 ~ mu); its backlog is therefore a transient cost.",
        "- The paper does not give pi* for the first two phases of Fig. 2(d); they are the square-root rule's "
        f"(cases.two_queue_target), which also gives the paper's {two_queue_target((0.4, 0.3))} for (0.4, 0.3).",
        "- Where a paper-variant budget hits a cap (the size's cap, or a case's own paper_cap), '>= Nx' is below "
        "100x; the ratio column says so by the number.",
        "- spge_path4's default variant simulates each antithetic pair of rollouts with common random numbers "
        "(runner.common_random_numbers, case extra 'crn'): the estimator is SPGE's antithetic GradEst, only the "
        "rollouts' random streams are shared; the paper draws them independently.",
    ]
    return lines
