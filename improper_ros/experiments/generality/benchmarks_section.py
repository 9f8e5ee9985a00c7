"""BENCHMARKS.md's "Generality" and "PPO" sections, rendered from bench/generality.py's JSON (pure functions).

Every number comes from the file; the verdicts are computed here from its summaries, against the
issue's targets: on every task the median normalised final score >= TARGET and never below the
start; on the queues and the robot a learner reaches TARGET in at most 1/PPO_FACTOR of PPO's steps,
or PPO does not reach it within the budget.
"""

from __future__ import annotations

import math
from typing import Any

from improper_ros.experiments.generality.scoring import TARGET

PPO = "PPO"
PPO_FACTOR = 5
PPO_TASK_KINDS = ("queue", "robot")  # where the issue asks for the comparison with PPO


def _number(value: float | None, digits: int = 2) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def _steps(steps: int | None, budget: int) -> str:
    return f"not within {budget:,}" if steps is None else f"{steps:,}"


def _mixture(probabilities: list[float]) -> str:
    return "(" + ", ".join(f"{p:.2g}" for p in probabilities) + ")"


def _learners(data: dict[str, Any]) -> list[str]:
    return [spec["label"] for spec in data["learners"]]


def _header(data: dict[str, Any]) -> list[str]:
    specs = "; ".join(f"`{s['label']}` = `{s['spec']}` (settings {s['settings'] or 'the defaults'})"
                      for s in data["learners"])
    scale = "" if data.get("scale", 1.0) == 1.0 else f", budgets and windows scaled by {data['scale']:g}"
    return [f"{data['seeds']} seeds{scale}, on {data['where']}, "
            f"{data['seconds'] / 60:.0f} min wall. Learners: {specs}.", ""]


def generality_lines(data: dict[str, Any]) -> list[str]:
    """The suite's two tables: the fixed policies' values, then every learner's normalised start -> final."""
    learners = _learners(data)
    lines = [*_header(data),
             "Every policy of a task is judged the same way on the same seeds (judging seed 1000 + s for seed s): "
             "continuing tasks over a window after a warm-up, episodic ones over whole episodes, the robot over "
             "whole laps after a warm-up lap. The best fixed mixture (a simplex grid plus uniform) is picked, for "
             "each seed, on the other seeds (leave one out); the in-sample pick (each seed's best on its own "
             "draws) is shown beside it. Normalised: 0 = the worse base policy, 1 = the best fixed mixture out of "
             "sample; median over seeds. Value: higher is better (minus the mean backlog, minus the mean |cte| in "
             "m, the mean return).", "",
             "| task | base policies (rule) | worse base | best base alone | uniform | best fixed (out of sample) | "
             "best fixed in sample | start |", "|---|---|---|---|---|---|---|---|"]
    for name, task in data["tasks"].items():
        s = task["summary"]
        worst_value = s["base"][str(s["worst_base"])]["metrics"]["value"]
        uniform = s["uniform"]["metrics"]["value"] if s["uniform"] else None
        picks = {_mixture(p) for p in s["best_fixed_picks"]}
        lines.append(f"| {name} | {', '.join(task['labels'])} | {_number(worst_value, 3)} "
                     f"({task['labels'][s['worst_base']]}) | {_number(s['best_base']['metrics']['value'], 3)} | "
                     f"{_number(uniform, 3)} | {_number(s['best_fixed']['metrics']['value'], 3)} "
                     f"{' / '.join(sorted(picks))} | {_number(s['best_fixed_in_sample']['metrics']['value'], 3)} | "
                     f"{'uniform' if task['start'] is None else _mixture(task['start'])} |")
    lines += ["", f"Normalised median score of each learner, start -> final, and the steps after which the median "
              f"stays >= {TARGET:g} (checkpoints of the budget):", "",
              "| task | budget | " + " | ".join(learners) + " |", "|---|---|" + "---|" * len(learners)]
    failing: dict[str, list[str]] = {label: [] for label in learners}
    for name, task in data["tasks"].items():
        cells = []
        for label in learners:
            row = task["summary"]["learners"][label]
            cells.append(f"{_number(row['start'])} -> **{_number(row['final'])}** "
                         f"({_steps(row['steps_to_target'], task['budget'])})")
            if not (row["final"] >= TARGET and row["final"] >= row["start"]):
                failing[label].append(name)
        lines.append(f"| {name} | {task['budget']:,} | " + " | ".join(cells) + " |")
    lines += ["", f"Target (issue 25): on every task the median normalised final score >= {TARGET:g}, and never "
              "below its start."]
    for label, tasks in failing.items():
        verdict = "met on every task" if not tasks else f"NOT met on {len(tasks)} of {len(data['tasks'])}: " \
                                                         + ", ".join(tasks)
        lines.append(f"- `{label}`: {verdict}.")
    return [*lines, ""]


def ppo_lines(data: dict[str, Any]) -> list[str]:
    """Steps to TARGET and final scores of every learner and PPO, task by task, with the issue's verdicts."""
    if not data.get("ppo"):
        return ["Not measured (bench/generality.py --ppo writes it).", ""]
    learners = _learners(data)
    lines = [*_header(data),
             "PPO: stable-baselines3's default PPO (MlpPolicy, VecNormalize on observations and rewards) choosing a "
             "base policy per step through the package's gym adapters, the same step budget; its greedy policy is "
             "judged at the same checkpoints, on the same seeds and windows as the mixtures. Scores on the "
             f"normalised scale (1 = the best fixed mixture, out of sample); steps = where the median stays "
             f">= {TARGET:g}.", "",
             "| task | budget | " + " | ".join(f"{label} steps | {label} final" for label in [*learners, PPO]) + " |",
             "|---|---|" + "---|---|" * (len(learners) + 1)]
    verdicts, above = [], []
    for name, task in data["tasks"].items():
        rows = task["summary"]["learners"]
        cells = [f"{_steps(rows[label]['steps_to_target'], task['budget'])} | {_number(rows[label]['final'])}"
                 for label in [*learners, PPO]]
        lines.append(f"| {name} | {task['budget']:,} | " + " | ".join(cells) + " |")
        if rows[PPO]["final"] > 1.0:
            above.append(f"{name} ({_number(rows[PPO]['final'])})")
        if task["kind"] in PPO_TASK_KINDS:
            ppo_steps = rows[PPO]["steps_to_target"]
            for label in learners:
                steps = rows[label]["steps_to_target"]
                met = steps is not None and (ppo_steps is None or steps * PPO_FACTOR <= ppo_steps)
                verdicts.append(f"- {name}, `{label}`: {_steps(steps, task['budget'])} against PPO's "
                                f"{_steps(ppo_steps, task['budget'])}: {'met' if met else 'NOT met'}.")
    lines += ["", f"Target (issue 25): on the queues and the robot a learner reaches {TARGET:g} in at most "
              f"1/{PPO_FACTOR} of PPO's steps, or PPO does not reach it within the budget.", *verdicts, ""]
    lines.append("PPO's policy looks at the state, so it can end above the best stationary mixture (score > 1); "
                 + (f"it does on: {', '.join(above)}." if above else "it does on no task here."))
    contextual = [s["label"] for s in data["learners"] if s["settings"].get("policy_features") not in (None, "none")]
    if contextual:
        lines.append(f"The contextual mixtures ({', '.join(contextual)}: softmax(Theta f(s)), ACIL with "
                     "policy_features) look at the state too; their columns are the like-for-like comparison.")
    return [*lines, ""]
