"""The suite on the trial engine: rules first, then per task the fixed mixtures, then its learners (and PPO).

Per task and seed s = 0 .. seeds-1: every point of the simplex grid (its corners are the base
policies alone) and the uniform mixture are judged on the judging seed of s; the start is then
chosen ("far" tasks: from the grid's medians, see tasks.py); every learner named, and PPO when
asked, learns from it on seed s for the task's budget and is judged at its checkpoints on the
judging seed of s. A base policy alone on a deterministic task (the robot twin) is judged once: no
draw of its run depends on the seed. scoring.summarise turns the results into the task's table.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from improper_ros.core.simplex_grid import simplex_grid
from improper_ros.experiments.generality.learner_specs import LearnerSpec
from improper_ros.experiments.generality.runs import EVAL_OFFSET, fixed_task, learner_task, rule_task
from improper_ros.experiments.generality.scoring import pick, summarise
from improper_ros.experiments.generality.tasks import SuiteTask, suite_task
from improper_ros.experiments.trials.engine import Engine, Stage
from improper_ros.experiments.trials.tasks import Outcome

PPO = "PPO"
FAR = 0.8  # the far start's weight on one base policy


def fixed_points(num_controllers: int, step: float) -> list[tuple[float, ...]]:
    """The simplex grid, with the uniform mixture added when the grid lacks it."""
    points = simplex_grid(num_controllers, step)
    uniform = tuple([1.0 / num_controllers] * num_controllers)
    return points if any(np.allclose(p, uniform) for p in points) else [*points, uniform]


def far_start(points: Sequence[Sequence[float]], results: list[list[dict[str, Any]]]) -> list[float]:
    """Of the mixtures with FAR on one base policy, the one farthest (max-norm) from the in-sample best fixed point."""
    best = np.asarray(points[pick(results, range(len(results[0])))])
    m = best.size
    starts = [np.where(np.arange(m) == i, FAR, (1.0 - FAR) / (m - 1)) for i in range(m)]
    return [float(p) for p in max(starts, key=lambda start: float(np.max(np.abs(start - best))))]


def run_suite(tasks: Sequence[SuiteTask], learners: Sequence[LearnerSpec], seeds: int, engine: Engine,
              with_ppo: bool = False, scale: float = 1.0) -> dict[str, Any]:
    """Every task's rule, judged fixed mixtures, learner runs and summary, as one JSON-able dict per task."""
    rules = {task.name: outcome.value for task, outcome in zip(tasks, engine.run([rule_task(t.name) for t in tasks]),
                                                               strict=True)}
    stages, plans = [], []
    for task in tasks:
        scaled = suite_task(task.name, scale)
        controllers = rules[task.name]["controllers"]
        points = fixed_points(len(controllers), task.grid_step)
        jobs = [fixed_task(task.name, scale, controllers, p,
                           0 if task.deterministic and max(p) == 1.0 else seed)
                for p in points for seed in range(seeds)]
        plan: dict[str, Any] = {"task": scaled, "points": points, "controllers": controllers}
        plans.append(plan)
        stages.append(Stage(jobs, then=lambda outcomes, plan=plan: _learning(plan, outcomes, learners, seeds,
                                                                             with_ppo, scale)))
    finished = engine.run_stages(stages)
    return {plan["task"].name: _task_result(plan, rules[plan["task"].name], first, second, learners, seeds, with_ppo)
            for plan, (first, second) in zip(plans, finished, strict=True)}


def _grid_results(points: Sequence[Any], outcomes: list[Outcome], seeds: int) -> list[list[dict[str, Any]]]:
    return [[outcomes[i * seeds + s].value for s in range(seeds)] for i in range(len(points))]


def _learning(plan: dict[str, Any], outcomes: list[Outcome], learners: Sequence[LearnerSpec], seeds: int,
              with_ppo: bool, scale: float) -> list:
    task, controllers = plan["task"], plan["controllers"]
    plan["start"] = None if task.start == "uniform" else far_start(plan["points"],
                                                                   _grid_results(plan["points"], outcomes, seeds))
    jobs = [learner_task(task.name, scale, controllers, spec.settings, plan["start"], seed, spec.label)
            for spec in learners for seed in range(seeds)]
    if with_ppo:
        from improper_ros.experiments.generality.ppo import ppo_task

        jobs += [ppo_task(task.name, scale, controllers, seed) for seed in range(seeds)]
    return jobs


def _task_result(plan: dict[str, Any], rule: dict[str, Any], first: list[Outcome], second: list[Outcome],
                 learners: Sequence[LearnerSpec], seeds: int, with_ppo: bool) -> dict[str, Any]:
    task = plan["task"]
    grid = _grid_results(plan["points"], first, seeds)
    fixed = [{"probabilities": list(p), "results": results} for p, results in zip(plan["points"], grid, strict=True)]
    runs = {spec.label: [second[k * seeds + s].value for s in range(seeds)] for k, spec in enumerate(learners)}
    if with_ppo:
        runs[PPO] = [second[len(learners) * seeds + s].value for s in range(seeds)]
    return {
        "title": task.title, "kind": task.kind, "budget": task.budget, "judge": task.judge.as_dict(),
        "grid_step": task.grid_step, "labels": rule["labels"], "rule": rule["rule"], "start": plan["start"],
        "learners": {spec.label: {**spec.as_dict(), "class": runs[spec.label][0]["learner"]} for spec in learners},
        "fixed": fixed, "runs": runs, "summary": summarise(fixed, runs),
        "eval_offset": EVAL_OFFSET,
    }
