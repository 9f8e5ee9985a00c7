"""`experiment paper`: every case of Sec. 5 and the appendix, both variants, baselines, tables.

For each case: the default variant (package defaults: ACILConfig() or
SPGEConfig.fast()) over `trials` seeds on the case's whole rate schedule, then
the paper's hyperparameters (ACILConfig.paper() or SPGEConfig()) phase by
phase: a stationary run per phase (rates between two switches), started at the
previous phase's pi* (phase 0: the case's start), with a budget of 100x the
default's median steps to that phase's pi*. So "> budget" proves >= 100x.

Convergence (evaluate.convergence.enter_and_hold): steps from the phase's
start until the mixture is within 0.05 of the phase's pi* and stays there to
the phase's end (the next switch, or the end of the run); a run already inside
the band at the phase's start is not credited.

Every trial is a task (experiments/trials) run by one Engine, in stages: each case's default trials
and baselines, then its paper-variant trials, whose budgets they set; beside them the tables' tasks
(tables.py: the delay table's trials, the falls table's learning and episodes, the delta rule's scans,
the path-graph analysis's rollouts), none larger than a paper trial. Results come back in task order
and each trial has its own seed, so the summary does not depend on the number of workers or on which
finished first; finished tasks are cached in OUT/.trials, so a run restarted with the same OUT runs
only what is missing.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from improper_ros.evaluate.convergence import enter_and_hold, median_steps
from improper_ros.experiments.paper import trial_tasks
from improper_ros.experiments.paper.cases import (
    SIZE_SETTINGS,
    SPEEDUP,
    PaperCase,
    Phase,
    Size,
    case_steps,
    select_cases,
)
from improper_ros.experiments.paper.runner import Trial
from improper_ros.experiments.paper.stats import c_t_summary
from improper_ros.experiments.trials import tasks
from improper_ros.experiments.trials.engine import Engine, Stage
from improper_ros.experiments.trials.tasks import Outcome, Task

if TYPE_CHECKING:  # the tables' module loads the simulator
    from improper_ros.experiments.paper.tables import TablePlan


def cartpole_mixture_target(points: int, trials: int) -> dict[str, Any]:
    """Middle of the plateau of most steps upright over a grid of p = pi(K_opt + Delta)."""
    from improper_ros.experiments.paper.cartpole_table import evaluate_mixture

    gains, env = trial_tasks.cartpole()
    pair = [gains["K_opt+Delta"], gains["K_opt-Delta"]]
    grid = np.linspace(0.0, 1.0, points)
    upright = [evaluate_mixture(env, pair, np.array([p, 1 - p]), trials, progress=False)["mean_steps"] for p in grid]
    best = np.flatnonzero(np.asarray(upright) >= max(upright) - 1e-9)
    p = float(grid[best].mean())
    return {"target": [p, 1 - p], "grid": grid.tolist(), "mean_steps_upright": upright}


def _variant_block(case: PaperCase, trials: list[Trial]) -> dict[str, Any]:
    probabilities = np.stack([t.probabilities for t in trials])
    c_t, c_T = c_t_summary(probabilities, case.support())
    return {
        "steps": trials[0].steps, "mean": probabilities.mean(axis=0).tolist(),
        "std": probabilities.std(axis=0).tolist(), "c_t": c_t.tolist(), "c_T": c_T,
        "final": probabilities[:, -1].mean(axis=0).tolist(), "finals": probabilities[:, -1].tolist(),
        "run_steps": trials[0].steps[-1],
        "trials": len(trials),
    }


def _phase_hits(trials: list[Trial], phase: Phase) -> dict[str, Any]:
    found = [enter_and_hold(t.steps, t.probabilities, phase.target, phase.start, phase.end) for t in trials]
    hits = [f.hit for f in found]
    return {"hits": hits, "median_hit": median_steps(hits), "started_inside": sum(f.started_inside for f in found)}


class CasePlan:
    """One case's tasks and how their outcomes make the case's result.

    Stage 1: the default variant over the whole schedule (trial k with seed `seed + k`), the cartpole's
    grid target. Stage 2: the paper variant phase by phase, with a budget of SPEEDUP x the default's
    median steps (so "> budget" proves >= SPEEDUP x). Apart, waited for by nothing but the result: the
    baselines of an ACIL case.
    """

    def __init__(self, case: PaperCase, size: Size, seed: int) -> None:
        self.case, self.size, self.seed = case, size, seed
        self.steps = case_steps(case, size)
        self.seconds = 0.0
        self.baseline_seeds = [seed + s for s in range(min(size.baseline_trials, size.trials))]

    def first_tasks(self) -> list[Task]:
        case, size = self.case, self.size
        found = [trial_tasks.trial(case, case.family, "default", self.steps, self.seed + s) for s in range(size.trials)]
        if case.name == "spge_cartpole_mixture":
            found.append(tasks.call("improper_ros.experiments.paper.pipeline:cartpole_mixture_target",
                                    points=size.baseline_grid, trials=min(size.cartpole_trials, 30)))
        return found

    def baseline_tasks(self) -> list[Task]:
        if self.case.family != "nac":
            return []
        from improper_ros.experiments.paper.baselines import baseline_tasks

        return baseline_tasks(self.case, self.steps, self.baseline_seeds, self.size.baseline_grid)

    def take_baselines(self, outcomes: list[Outcome]) -> None:
        self.seconds += sum(o.seconds for o in outcomes)
        self.baseline_outcomes = [o.value for o in outcomes]

    def take_first(self, outcomes: list[Outcome]) -> None:
        self.seconds += sum(o.seconds for o in outcomes)
        count = self.size.trials
        self.default = [o.value for o in outcomes[:count]]
        self.extra: dict[str, Any] = {}
        if self.case.name == "spge_cartpole_mixture":
            grid = outcomes[count].value
            self.extra["grid_target"] = grid
            self.case = dataclasses.replace(self.case, target=tuple(grid["target"]))
        case, size = self.case, self.size
        self.phases = []
        for phase in case.phases(self.steps):
            mine = _phase_hits(self.default, phase)
            # budget: SPEEDUP x the default's median, so "> budget" proves >= SPEEDUP x; if the default did
            # not get there, the paper variant gets the same phase length (no ratio is claimed then)
            reference = mine["median_hit"]
            budget = phase.end - phase.start if reference is None else SPEEDUP * max(reference, case.record_every)
            budget = min(budget, size.paper_cap, case.extra.get("paper_cap", size.paper_cap))
            budget = math.ceil(budget / case.record_every) * case.record_every
            self.phases.append((phase, mine, reference, budget))

    def paper_tasks_after(self, outcomes: list[Outcome]) -> list[Task]:
        """Stage 2's tasks, from stage 1's outcomes."""
        self.take_first(outcomes)
        return [trial_tasks.paper(self.case.phase_case(phase), budget, self.seed + s)
                for phase, _, _, budget in self.phases for s in range(self.size.paper_trials)]

    def result(self, paper_outcomes: list[Outcome]) -> dict[str, Any]:
        case = self.case
        self.seconds += sum(o.seconds for o in paper_outcomes)
        count = self.size.paper_trials
        phases, paper_trials = [], []
        for k, (phase, mine, reference, budget) in enumerate(self.phases):
            trials = [o.value for o in paper_outcomes[k * count:(k + 1) * count]]
            paper_trials.append(trials)
            theirs = _phase_hits(trials, dataclasses.replace(phase, start=0, end=budget))
            speedup = None
            if reference is not None:
                denominator = max(reference, case.record_every)  # hits are measured on the checkpoint grid
                value = theirs["median_hit"] if theirs["median_hit"] is not None else budget
                speedup = {"value": value / denominator, "lower_bound": theirs["median_hit"] is None}
            phases.append({"index": phase.index, "start": phase.start, "end": phase.end, "rates": list(phase.rates),
                           "target": list(phase.target), "paper_start": list(case.phase_case(phase).start or ()),
                           "default": mine, "paper": theirs, "paper_budget": budget, "speedup": speedup})
        result: dict[str, Any] = {
            "case": dataclasses.asdict(case), "steps": self.steps, "after": case.last_switch(self.steps),
            "default": _variant_block(case, self.default), "paper": _concatenated_block(case, paper_trials),
            "phases": phases, "paper_budget": sum(p["paper_budget"] for p in phases),
            "seconds": self.seconds, **self.extra,
        }
        if case.family == "nac":
            from improper_ros.experiments.paper.baselines import baselines_from, score_trial

            own = {"nac": [score_trial(case, t) for t in self.default[:len(self.baseline_seeds)]]}
            result["baselines"] = baselines_from(case, self.baseline_seeds, self.size.baseline_grid,
                                                 self.baseline_outcomes, own)
        return result


def _concatenated_block(case: PaperCase, per_phase: list[list[Trial]]) -> dict[str, Any]:
    """The paper variant's phase runs laid end to end (step offsets added), for the plot and c_t."""
    joined = []
    for seed_trials in zip(*per_phase, strict=True):
        steps: list[int] = []
        probabilities = []
        for trial in seed_trials:
            offset = steps[-1] if steps else 0
            first = 1 if steps else 0  # the next phase's step 0 would repeat the previous phase's last step
            steps += [offset + s for s in trial.steps[first:]]
            probabilities.append(trial.probabilities[first:])
        joined.append(Trial(seed_trials[0].seed, steps, np.concatenate(probabilities), np.empty(0), 0))
    return _variant_block(case, joined)


def _table_plans(size_name: str, size: Size, seed: int, selected: list[PaperCase]) -> list[TablePlan]:
    from improper_ros.experiments.paper.tables import DelayPlan, FallsPlan, Path4AnalysisPlan

    tiny = size_name == "tiny"
    found: list[TablePlan] = [DelayPlan(size.delay_trials, seed),
                              FallsPlan(size.cartpole_trials, 300 if tiny else 150_000, 50 if tiny else 500,
                                        search_delta=not tiny, seed=seed)]
    if any(c.name == "spge_path4" for c in selected):
        found.append(Path4AnalysisPlan(select_cases(["spge_path4"])[0], size.path4_pairs, seed))
    return found


def _submission_order(plans: list[CasePlan], trials: dict[str, Stage], baselines: dict[str, Stage],
                      tables: dict[str, list[Stage]]) -> list[Stage]:
    """The stages in the order the engine takes them up (results never depend on it; the wall time does).

    First the cases whose paper variant runs step by step (queues, the chain), whose paper trials can take
    SPEEDUP x their default's median steps: started early, the longest of them is done long before the
    run; then the cartpole cases, whose paper variant runs batched and short, and the tables' stages
    with follow-ups (the falls table's learned rows); last what nothing waits for, the baselines and
    the other tables' tasks, which fill the workers to the end.
    """
    sequential = [trials[p.case.name] for p in plans if p.case.env != "cartpole"]
    batched = [trials[p.case.name] for p in plans if p.case.env == "cartpole"]
    table_stages = [stage for found in tables.values() for stage in found]
    return [*sequential, *batched, *(s for s in table_stages if s.then is not None), *baselines.values(),
            *(s for s in table_stages if s.then is None)]


def run_paper(out: Path, size_name: str = "quick", cases: list[str] | None = None,
              tables: bool = True, progress: bool = True, seed: int = 0, trials: int | None = None,
              workers: int | None = None, scheduler: str | None = None, cache: bool = True) -> dict[str, Any]:
    """Every selected case, the tables and the analyses into out/; `trials` overrides the size's count.

    `workers` local processes (default: the CPU count; 0 runs in this process) or the Dask scheduler
    at `scheduler`; finished tasks are cached in out/.trials unless `cache` is false.
    """
    from improper_ros.experiments.paper.plots import plot_case
    from improper_ros.experiments.paper.report import write_report

    size = SIZE_SETTINGS[size_name]
    if trials is not None:
        size = dataclasses.replace(size, trials=trials)
    selected = select_cases(cases)
    out.mkdir(parents=True, exist_ok=True)
    began = time.perf_counter()
    plans = [CasePlan(case, size, seed) for case in selected]
    with Engine(workers, scheduler, out / ".trials" if cache else None, progress, desc="paper") as engine:
        table_plans = _table_plans(size_name, size, seed, selected) if tables else []
        # a case's paper-variant trials start as soon as its default trials are done (they set the budgets)
        trials = {plan.case.name: Stage(plan.first_tasks(), then=plan.paper_tasks_after) for plan in plans}
        baselines = {plan.case.name: Stage(plan.baseline_tasks()) for plan in plans}
        table_stages = {plan.name: plan.stages() for plan in table_plans}
        order = _submission_order(plans, trials, baselines, table_stages)
        done = {id(stage): outcomes for stage, outcomes in zip(order, engine.run_stages(order), strict=True)}
        results = {}
        for plan in plans:
            plan.take_baselines(done[id(baselines[plan.case.name])][0])
            results[plan.case.name] = plan.result(done[id(trials[plan.case.name])][1])
        table_results = {plan.name: plan.result([done[id(stage)] for stage in table_stages[plan.name]])
                         for plan in table_plans}
        ran, where, timings = engine.ran, engine.where, list(engine.timings.values())
        hits = engine.cache.hits if engine.cache is not None else 0
        refused = engine.cache.rejected if engine.cache is not None else []
        removed = engine.cache.removed_partial if engine.cache is not None else []
    all_outcomes = [o for first, second in done.values() for o in (*first, *second)]
    for name, result in results.items():
        plot_case(result, out / f"{name}.png")
    summary: dict[str, Any] = {"size": size_name, "size_settings": dataclasses.asdict(size), "seed": seed,
                               "cases": results}
    summary.update(table_results)
    summary["seconds"] = time.perf_counter() - began
    # the workers' CPU time: on a shared 2-core machine wall time also measures the other tenants
    summary["cpu_seconds"] = sum(o.cpu_seconds for o in all_outcomes)
    longest = max(timings, key=lambda timing: timing[1], default=("", 0.0))
    summary["engine"] = {"where": where, "tasks": ran + hits, "ran": ran, "cached": hits,
                         "refused_cache_entries": refused, "removed_partial_files": removed,
                         "task_seconds": sum(o.seconds for o in all_outcomes),
                         "longest_task": {"label": longest[0], "seconds": longest[1]},
                         "critical_path_seconds": critical_path(list(done.values()))}
    write_report(summary, out)
    return summary


def critical_path(done: list[tuple[list[Outcome], list[Outcome]]]) -> float:
    """The longest chain of tasks that must run one after the other: a stage's longest task, then its longest
    follow-up (which starts only once the whole stage is done). No number of workers makes a run shorter."""
    return max((max((o.seconds for o in first), default=0.0) + max((o.seconds for o in second), default=0.0)
                for first, second in done), default=0.0)


TIMINGS = ("seconds", "cpu_seconds", "engine")


def without_timings(value: Any) -> Any:
    """A summary with its timings and the engine's report taken out: what must not depend on the workers."""
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if k not in TIMINGS}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value
