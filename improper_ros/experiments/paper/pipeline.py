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

Every trial is a task (experiments/trials) run by one Engine, in two stages: first all cases'
default trials, baselines and tables, then the paper-variant trials whose budgets the first stage
sets. Results come back in task order and each trial has its own seed, so the summary does not
depend on the number of workers or on which finished first; finished tasks are cached in
OUT/.trials, so a run restarted with the same OUT runs only what is missing.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from improper_ros.evaluate.convergence import enter_and_hold, median_steps
from improper_ros.experiments.paper.cases import SIZE_SETTINGS, PaperCase, Phase, Size, case_steps, select_cases
from improper_ros.experiments.paper.runner import Trial, run_trial
from improper_ros.experiments.paper.stats import c_t_summary
from improper_ros.experiments.trials import tasks
from improper_ros.experiments.trials.engine import Engine, Stage
from improper_ros.experiments.trials.tasks import Outcome, Task

SPEEDUP = 100


def cartpole_setup() -> tuple[dict[str, np.ndarray], Any]:
    """Gains of Fig. 2(a)/(b): the cartpole table's Delta at the paper's operating point."""
    from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv
    from improper_ros.experiments.paper.cartpole_operating_points import PAPER_DELTA
    from improper_ros.experiments.paper.cartpole_table import design_gains

    env = CartpoleEnv(CartpoleConfig())
    gains = design_gains(env, PAPER_DELTA)
    return {"K_opt": gains["K_opt"], "K_opt+Delta": gains["K1"], "K_opt-Delta": gains["K2"]}, env


def cartpole_mixture_target(points: int, trials: int) -> dict[str, Any]:
    """Middle of the plateau of most steps upright over a grid of p = pi(K_opt + Delta)."""
    from improper_ros.experiments.paper.cartpole_table import evaluate_mixture

    gains, env = tasks.cartpole_setup()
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


def paper_trial(case: PaperCase, steps: int, seed: int, cartpole: Any | None) -> Trial:
    """One paper-variant trial of a stationary case for `steps` steps (batched physics for the cartpole)."""
    if case.env == "cartpole":
        from improper_ros.core.spge import SPGEConfig
        from improper_ros.experiments.paper.batched import spge_cartpole_trial
        from improper_ros.experiments.paper.runner import initial_theta

        gains, env = cartpole
        config = SPGEConfig(theta_init=initial_theta(case, seed), gradient_norm=10.0)  # as make_learner's paper
        checkpoints, mixtures, _ = spge_cartpole_trial(config, [gains[n] for n in case.controllers], env, steps,
                                                       seed, case.record_every)
        return Trial(seed, checkpoints, mixtures, np.empty(0), 0)
    return run_trial(case, case.family, "paper", steps, seed)


class CasePlan:
    """One case's tasks and how their outcomes make the case's result.

    Stage 1: the default variant over the whole schedule (trial k with seed `seed + k`), the baselines
    of an ACIL case, the cartpole's grid target. Stage 2: the paper variant phase by phase, with a budget
    of SPEEDUP x the default's median steps (so "> budget" proves >= SPEEDUP x).
    """

    def __init__(self, case: PaperCase, size: Size, seed: int) -> None:
        self.case, self.size, self.seed = case, size, seed
        self.steps = case_steps(case, size)
        self.seconds = 0.0
        self.baseline_seeds = [seed + s for s in range(min(size.baseline_trials, size.trials))]

    def first_tasks(self) -> list[Task]:
        case, size = self.case, self.size
        found = [tasks.trial(case, case.family, "default", self.steps, self.seed + s) for s in range(size.trials)]
        if case.name == "spge_cartpole_mixture":
            found.append(tasks.call("improper_ros.experiments.paper.pipeline:cartpole_mixture_target",
                                    points=size.baseline_grid, trials=min(size.cartpole_trials, 30)))
        if case.family == "nac":
            from improper_ros.experiments.paper.baselines import baseline_tasks

            found += baseline_tasks(case, self.steps, self.baseline_seeds, size.baseline_grid)
        return found

    def take_first(self, outcomes: list[Outcome]) -> None:
        self.seconds += sum(o.seconds for o in outcomes)
        count = self.size.trials
        self.default = [o.value for o in outcomes[:count]]
        rest = outcomes[count:]
        self.extra: dict[str, Any] = {}
        if self.case.name == "spge_cartpole_mixture":
            self.extra["grid_target"] = rest[0].value
            self.case = dataclasses.replace(self.case, target=tuple(rest[0].value["target"]))
            rest = rest[1:]
        self.baseline_outcomes = [o.value for o in rest]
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
        return [tasks.paper(self.case.phase_case(phase), budget, self.seed + s)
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


def _table_tasks(size_name: str, size: Size, seed: int, selected: list[PaperCase]) -> dict[str, list[Task]]:
    from improper_ros.experiments.paper.tables import delay_tasks, falls_tasks

    tiny = size_name == "tiny"
    found = {"delay_table": delay_tasks(size.delay_trials, seed=seed),
             "falls_table": falls_tasks(size.cartpole_trials, 300 if tiny else 150_000, 50 if tiny else 500,
                                        search_delta=not tiny, seed=seed)}
    if any(c.name == "spge_path4" for c in selected):
        found["path4_analysis"] = [tasks.call("improper_ros.experiments.paper.path4_analysis:mer_vs_max_weight",
                                              case=select_cases(["spge_path4"])[0], pairs=size.path4_pairs,
                                              seed=seed)]
    return found


def _tables_from(size: Size, seed: int, outcomes: dict[str, list[Outcome]]) -> dict[str, Any]:
    from improper_ros.experiments.paper.tables import delay_table_from, falls_table_from

    found = {"delay_table": delay_table_from(size.delay_trials, [o.value for o in outcomes["delay_table"]],
                                             seed=seed),
             "falls_table": falls_table_from([o.value for o in outcomes["falls_table"]])}
    if "path4_analysis" in outcomes:
        found["path4_analysis"] = outcomes["path4_analysis"][0].value
    return found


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
        table_tasks = _table_tasks(size_name, size, seed, selected) if tables else {}
        # a case's paper-variant trials start as soon as its default trials are done (they set the budgets)
        stages = [Stage(plan.first_tasks(), then=plan.paper_tasks_after) for plan in plans]
        done = engine.run_stages([*stages, *(Stage(t) for t in table_tasks.values())])
        results = {plan.case.name: plan.result(second) for plan, (_, second) in zip(plans, done, strict=False)}
        table_outcomes = {name: first for name, (first, _) in zip(table_tasks, done[len(plans):], strict=True)}
        ran, where = engine.ran, engine.where
        hits = engine.cache.hits if engine.cache is not None else 0
        refused = engine.cache.rejected if engine.cache is not None else []
    all_outcomes = [o for first, second in done for o in (*first, *second)]
    for name, result in results.items():
        plot_case(result, out / f"{name}.png")
    summary: dict[str, Any] = {"size": size_name, "size_settings": dataclasses.asdict(size), "seed": seed,
                               "cases": results}
    if tables:
        summary.update(_tables_from(size, seed, table_outcomes))
    summary["seconds"] = time.perf_counter() - began
    # the workers' CPU time: on a shared 2-core machine wall time also measures the other tenants
    summary["cpu_seconds"] = sum(o.cpu_seconds for o in all_outcomes)
    summary["engine"] = {"where": where, "tasks": ran + hits, "ran": ran, "cached": hits,
                         "refused_cache_entries": refused, "task_seconds": sum(o.seconds for o in all_outcomes)}
    write_report(summary, out)
    return summary


TIMINGS = ("seconds", "cpu_seconds", "engine")


def without_timings(value: Any) -> Any:
    """A summary with its timings and the engine's report taken out: what must not depend on the workers."""
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if k not in TIMINGS}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value
