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
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from improper_ros.evaluate.convergence import enter_and_hold, median_steps
from improper_ros.experiments.paper.cases import SIZE_SETTINGS, PaperCase, Phase, Size, case_steps, select_cases
from improper_ros.experiments.paper.runner import Trial, run_trial
from improper_ros.experiments.paper.stats import c_t_summary

SPEEDUP = 100


def _cartpole_setup() -> tuple[dict[str, np.ndarray], Any]:
    """Gains of Fig. 2(a)/(b): the cartpole table's Delta at the paper's operating point."""
    from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv
    from improper_ros.experiments.paper.cartpole_operating_points import PAPER_DELTA
    from improper_ros.experiments.paper.cartpole_table import design_gains

    env = CartpoleEnv(CartpoleConfig())
    gains = design_gains(env, PAPER_DELTA)
    return {"K_opt": gains["K_opt"], "K_opt+Delta": gains["K1"], "K_opt-Delta": gains["K2"]}, env


def cartpole_mixture_target(gains: dict[str, np.ndarray], env: Any, points: int, trials: int) -> dict[str, Any]:
    """Middle of the plateau of most steps upright over a grid of p = pi(K_opt + Delta)."""
    from improper_ros.experiments.paper.cartpole_table import evaluate_mixture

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


def paper_trial(case: PaperCase, steps: int, seed: int, cartpole: Any | None, bar: tqdm) -> Trial:
    """One paper-variant trial of a stationary case for `steps` steps (batched physics for the cartpole)."""
    if case.env == "cartpole":
        from improper_ros.core.spge import SPGEConfig
        from improper_ros.experiments.paper.batched import spge_cartpole_trial
        from improper_ros.experiments.paper.runner import initial_theta

        gains, env = cartpole
        config = SPGEConfig(theta_init=initial_theta(case, seed), gradient_norm=10.0)  # as make_learner's paper
        checkpoints, mixtures, _ = spge_cartpole_trial(config, [gains[n] for n in case.controllers], env, steps,
                                                       seed, case.record_every)
        bar.update(steps)
        return Trial(seed, checkpoints, mixtures, np.empty(0), 0)
    return run_trial(case, case.family, "paper", steps, seed, progress=bar.update)


def run_case(case: PaperCase, size: Size, cartpole: Any | None, bar: tqdm, seed: int = 0) -> dict[str, Any]:
    """Default variant over the whole schedule; the paper variant phase by phase with >= 100x budgets.

    Trial k of either variant runs with seed `seed + k`.
    """
    steps = case_steps(case, size)
    extra: dict[str, Any] = {}
    if case.name == "spge_cartpole_mixture" and cartpole is not None:
        extra["grid_target"] = cartpole_mixture_target(*cartpole, size.baseline_grid, min(size.cartpole_trials, 30))
        case = dataclasses.replace(case, target=tuple(extra["grid_target"]["target"]))
    start = time.perf_counter()
    default = [run_trial(case, case.family, "default", steps, seed + s, cartpole=cartpole, progress=bar.update)
               for s in range(size.trials)]
    phases = []
    paper_trials: list[list[Trial]] = []
    for phase in case.phases(steps):
        mine = _phase_hits(default, phase)
        # budget: SPEEDUP x the default's median, so "> budget" proves >= SPEEDUP x; if the default did
        # not get there, the paper variant gets the same phase length (no ratio is claimed then)
        reference = mine["median_hit"]
        budget = phase.end - phase.start if reference is None else SPEEDUP * max(reference, case.record_every)
        budget = min(budget, size.paper_cap, case.extra.get("paper_cap", size.paper_cap))
        budget = math.ceil(budget / case.record_every) * case.record_every
        bar.total += size.paper_trials * budget
        bar.refresh()
        pcase = case.phase_case(phase)
        trials = [paper_trial(pcase, budget, seed + s, cartpole, bar) for s in range(size.paper_trials)]
        paper_trials.append(trials)
        theirs = _phase_hits(trials, dataclasses.replace(phase, start=0, end=budget))
        speedup = None
        if reference is not None:
            denominator = max(reference, case.record_every)  # hits are measured on the checkpoint grid
            value = theirs["median_hit"] if theirs["median_hit"] is not None else budget
            speedup = {"value": value / denominator, "lower_bound": theirs["median_hit"] is None}
        phases.append({"index": phase.index, "start": phase.start, "end": phase.end, "rates": list(phase.rates),
                       "target": list(phase.target), "paper_start": list(pcase.start or ()),
                       "default": mine, "paper": theirs, "paper_budget": budget, "speedup": speedup})
    result: dict[str, Any] = {
        "case": dataclasses.asdict(case), "steps": steps, "after": case.last_switch(steps),
        "default": _variant_block(case, default), "paper": _concatenated_block(case, paper_trials),
        "phases": phases, "paper_budget": sum(p["paper_budget"] for p in phases),
        "seconds": time.perf_counter() - start, **extra,
    }
    if case.family == "nac":
        from improper_ros.experiments.paper.baselines import run_baselines, score_trial

        count = min(size.baseline_trials, size.trials)
        own = {"nac": [score_trial(case, t) for t in default[:count]]}
        result["baselines"] = run_baselines(case, steps, [seed + s for s in range(count)], size.baseline_grid, own)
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


def run_paper(out: Path, size_name: str = "quick", cases: list[str] | None = None,
              tables: bool = True, progress: bool = True, seed: int = 0, trials: int | None = None) -> dict[str, Any]:
    """Every selected case, the tables and the analyses into out/; `trials` overrides the size's count."""
    from improper_ros.experiments.paper.plots import plot_case
    from improper_ros.experiments.paper.report import write_report

    size = SIZE_SETTINGS[size_name]
    if trials is not None:
        size = dataclasses.replace(size, trials=trials)
    selected = select_cases(cases)
    out.mkdir(parents=True, exist_ok=True)
    began, cpu_began = time.perf_counter(), time.process_time()
    cartpole = _cartpole_setup() if any(c.env == "cartpole" for c in selected) else None
    results: dict[str, Any] = {}
    total = sum(size.trials * case_steps(c, size) for c in selected)
    with tqdm(total=total, desc="paper", unit="step", unit_scale=True, disable=not progress) as bar:
        for case in selected:
            bar.set_postfix_str(case.name)
            results[case.name] = run_case(case, size, cartpole, bar, seed)
            plot_case(results[case.name], out / f"{case.name}.png")
    if cartpole is not None:
        cartpole[1].close()
    summary: dict[str, Any] = {"size": size_name, "size_settings": dataclasses.asdict(size), "seed": seed,
                               "cases": results}
    if tables:
        from improper_ros.experiments.paper.tables import delay_table, falls_table

        summary["delay_table"] = delay_table(size.delay_trials, seed=seed)
        tiny = size_name == "tiny"
        summary["falls_table"] = falls_table(size.cartpole_trials, 300 if tiny else 150_000, 50 if tiny else 500,
                                             search_delta=not tiny, seed=seed)
        if "spge_path4" in results:
            from improper_ros.experiments.paper.path4_analysis import mer_vs_max_weight

            summary["path4_analysis"] = mer_vs_max_weight(select_cases(["spge_path4"])[0], size.path4_pairs, seed)
    summary["seconds"] = time.perf_counter() - began
    # CPU time too: on a shared 2-core machine wall time also measures the other tenants
    summary["cpu_seconds"] = time.process_time() - cpu_began
    write_report(summary, out)
    return summary
