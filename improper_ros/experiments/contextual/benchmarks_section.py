"""BENCHMARKS.md's section on contextual mixtures, rendered from bench/contextual.py's JSON."""

from __future__ import annotations

from typing import Any

import numpy as np


def _median(values: list[float]) -> float:
    return float(np.median(values))


def _steps(steps: list[int | None]) -> str:
    held = [s for s in steps if s is not None]
    if not held:
        return f"never (0 of {len(steps)} seeds)"
    return f"median {np.median(held):,.0f} over the {len(held)} of {len(steps)} seeds that held"


def _queue_lines(title: str, case: dict[str, Any]) -> list[str]:
    lqf, stationary, contextual = (_median(case[k]) for k in ("lqf", "stationary", "contextual"))
    target = case["target"]
    rule = (f"{case['target_lqf_ratio']:g}x LQF's median = {target:.2f}" if case.get("target_lqf_ratio")
            else f"{target:g}")
    met = "met" if contextual <= target else "NOT met"
    p = case["best_stationary_p"]
    return [
        f"**{title}**, rates {tuple(case['rates'])}, {{serve:0, serve:1}}, contextual NAC from "
        f"pi(serve0) = {case['p_start']:g} (robust variant, policy_features {case['policy']['policy_features']}, "
        f"policy_feature_scale {case['policy']['policy_feature_scale']:g}); {case['seeds']} seeds x "
        f"{case['steps']:,} steps; tail backlog = mean over the last fifth, median over seeds.", "",
        "| policy | median tail backlog | min | max |", "|---|---|---|---|",
        f"| contextual NAC | {contextual:.2f} | {min(case['contextual']):.2f} | {max(case['contextual']):.2f} |",
        f"| LQF | {lqf:.2f} | {min(case['lqf']):.2f} | {max(case['lqf']):.2f} |",
        f"| best stationary mixture, pi(serve0) = {p:g} | {stationary:.2f} | {min(case['stationary']):.2f} | "
        f"{max(case['stationary']):.2f} |", "",
        f"Target tail backlog <= {rule}: {met} (contextual / LQF = {contextual / lqf:.2f}, contextual / best "
        f"stationary = {contextual / stationary:.2f}). Steps until every later {5000:,}-step window's mean "
        f"backlog is within the target: {_steps(case['steps_to_target'])}. The best stationary point was picked "
        f"from a grid of pi(serve0) in steps of 0.05 on {case['grid_seeds']} seeds, then measured on all.", "",
    ]


def _path_lines(case: dict[str, Any]) -> list[str]:
    contextual, mer, mw = (_median(case[k]) for k in ("contextual", "mer", "max_weight"))
    differences = case["paired_difference"]
    better = sum(d < 0 for d in differences)
    verdict = "below" if contextual < mer else "NOT below"
    return [
        f"**Path graph**, 4 queues at {case['rates'][0]:g}, the paper's five controllers "
        f"({', '.join(case['controllers'])}; MER ties by MaxWeight), contextual NAC from theta_0 = "
        f"{case['policy']['theta_init']} in every state (policy_features {case['policy']['policy_features']}, "
        f"scale {case['policy']['policy_feature_scale']:g}); {case['seeds']} seeds x {case['steps']:,} steps, "
        "mean delay by Little's law (tail backlog / total arrival rate), median over seeds, the same arrivals "
        "per seed for every policy.", "",
        "| policy | median mean delay | min | max |", "|---|---|---|---|",
        *(f"| {name} | {_median(case[key]):.2f} | {min(case[key]):.2f} | {max(case[key]):.2f} |"
          for name, key in (("contextual NAC", "contextual"), ("MER (best stationary)", "mer"),
                            ("MaxWeight", "max_weight"))),
        "",
        f"Contextual is {verdict} MER: {contextual - mer:+.2f} slots ({(contextual - mer) / mer:+.1%}) in the "
        f"medians, paired difference contextual - MER median {_median(differences):+.2f}, contextual lower on "
        f"{better} of {len(differences)} seeds (MaxWeight: {mw:.2f}).", "",
    ]


def _chain_lines(case: dict[str, Any]) -> list[str]:
    values = case["contextual"]
    above = sum(v > case["mixture"] for v in values)
    return [
        f"**Chain MDP** {{K1, K2}}, contextual NAC (policy_features {case['policy']['policy_features']} on the "
        f"one-hot state, identity critic features, the nac_chain case's add-ons), {case['seeds']} seeds x "
        f"{case['steps']:,} steps; exact V(s_1) at gamma = {case['discount']:g} of the last Theta.", "",
        "| policy | V(s_1) |", "|---|---|",
        f"| contextual NAC, median (min, max) | {_median(values):.4f} ({min(values):.4f}, {max(values):.4f}) |",
        f"| (0.5, 0.5) mixture, the best stationary | {case['mixture']:.4f} |",
        f"| always forward (gamma^8, the best any policy can do) | {case['always_forward']:.4f} |", "",
        f"Contextual above the (0.5, 0.5) mixture on {above} of {len(values)} seeds.", "",
    ]


def contextual_lines(result: dict[str, Any]) -> list[str]:
    """The section's body (after its heading)."""
    return [
        *_queue_lines("Two queues, equal rates", result["equal_rates"]),
        *_queue_lines("Two queues, unequal rates", result["unequal_rates"]),
        *_path_lines(result["path_graph"]),
        *_chain_lines(result["chain"]),
    ]
