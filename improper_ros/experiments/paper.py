"""`experiment paper`: every case of Sec. 5 and the appendix, both variants, baselines, tables.

For each case: the default variant (package defaults: ACILConfig() or
SPGEConfig.fast()) over `trials` seeds, then the paper's hyperparameters
(ACILConfig.paper() or SPGEConfig()) with a step budget of 100x the default's
median steps to the end state (capped per size), so "did not get there" is a
lower bound that still says >= 100x when the cap does not bind.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from improper_ros.experiments.paper_cases import SIZE_SETTINGS, PaperCase, Size, case_steps, select_cases
from improper_ros.experiments.paper_runner import Trial, run_trial
from improper_ros.experiments.paper_stats import c_t_summary, median_or_none, steps_to_target

SPEEDUP = 100


def _cartpole_setup() -> tuple[dict[str, np.ndarray], Any]:
    from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv
    from improper_ros.experiments.cartpole import design_gains

    env = CartpoleEnv(CartpoleConfig())
    gains = design_gains(env, 0.7, 11)
    return {"K_opt": gains["K_opt"], "K_opt+Delta": gains["K1"], "K_opt-Delta": gains["K2"]}, env


def cartpole_mixture_target(gains: dict[str, np.ndarray], env: Any, points: int, trials: int) -> dict[str, Any]:
    """Middle of the plateau of most steps upright over a grid of p = pi(K_opt + Delta)."""
    from improper_ros.experiments.cartpole import evaluate_mixture

    pair = [gains["K_opt+Delta"], gains["K_opt-Delta"]]
    grid = np.linspace(0.0, 1.0, points)
    upright = [evaluate_mixture(env, pair, np.array([p, 1 - p]), trials, progress=False)["mean_steps"] for p in grid]
    best = np.flatnonzero(np.asarray(upright) >= max(upright) - 1e-9)
    p = float(grid[best].mean())
    return {"target": [p, 1 - p], "grid": grid.tolist(), "mean_steps_upright": upright}


def _variant_block(case: PaperCase, trials: list[Trial], after: int) -> dict[str, Any]:
    probabilities = np.stack([t.probabilities for t in trials])
    c_t, c_T = c_t_summary(probabilities, case.support())
    hits = [steps_to_target(t.steps, t.probabilities, case.target, after=after) for t in trials]
    return {
        "steps": trials[0].steps, "mean": probabilities.mean(axis=0).tolist(),
        "std": probabilities.std(axis=0).tolist(),
        "c_t": c_t.tolist(), "c_T": c_T, "hits": hits, "median_hit": median_or_none(hits),
        "final": probabilities[:, -1].mean(axis=0).tolist(), "run_steps": len(trials[0].costs),
        "trials": len(trials),
    }


def run_case(case: PaperCase, size: Size, cartpole: Any | None, bar: tqdm) -> dict[str, Any]:
    steps = case_steps(case, size)
    extra: dict[str, Any] = {}
    if case.name == "spge_cartpole_mixture" and cartpole is not None:
        extra["grid_target"] = cartpole_mixture_target(*cartpole, size.baseline_grid, min(size.cartpole_trials, 30))
        case = dataclasses.replace(case, target=tuple(extra["grid_target"]["target"]))
    after = case.last_switch(steps)
    start = time.perf_counter()
    default = [run_trial(case, case.family, "default", steps, s, cartpole=cartpole, progress=bar.update)
               for s in range(size.trials)]
    block = _variant_block(case, default, after)
    reference = block["median_hit"] if block["median_hit"] is not None else steps - after
    budget = min(SPEEDUP * max(reference, case.record_every), size.paper_cap)
    paper_steps = after + math.ceil(budget / case.record_every) * case.record_every
    bar.total += size.paper_trials * paper_steps
    bar.refresh()
    paper = [run_trial(case, case.family, "paper", paper_steps, s, schedule_steps=steps, cartpole=cartpole,
                       progress=bar.update) for s in range(size.paper_trials)]
    paper_block = _variant_block(case, paper, after)
    speedup = None
    if block["median_hit"] is not None:
        paper_hit = paper_block["median_hit"]
        denominator = max(block["median_hit"], case.record_every)  # hits are measured on the checkpoint grid
        speedup = {"value": (paper_hit if paper_hit is not None else paper_steps - after) / denominator,
                   "lower_bound": paper_hit is None}
    result: dict[str, Any] = {
        "case": dataclasses.asdict(case), "steps": steps, "after": after, "default": block, "paper": paper_block,
        "paper_budget": paper_steps - after, "speedup": speedup, "seconds": time.perf_counter() - start, **extra,
    }
    if case.family == "nac":
        from improper_ros.experiments.paper_baselines import run_baselines, score_trial

        seeds = min(size.baseline_trials, size.trials)
        own = {"nac": [score_trial(case, t) for t in default[:seeds]]}
        result["baselines"] = run_baselines(case, steps, seeds, size.baseline_grid, own)
    return result


def run_paper(out: Path, size_name: str = "quick", cases: list[str] | None = None,
              tables: bool = True, progress: bool = True) -> dict[str, Any]:
    from improper_ros.experiments.paper_plots import plot_case
    from improper_ros.experiments.paper_report import write_report

    size = SIZE_SETTINGS[size_name]
    selected = select_cases(cases)
    out.mkdir(parents=True, exist_ok=True)
    began = time.perf_counter()
    cartpole = _cartpole_setup() if any(c.env == "cartpole" for c in selected) else None
    results: dict[str, Any] = {}
    total = sum(size.trials * case_steps(c, size) for c in selected)
    with tqdm(total=total, desc="paper", unit="step", unit_scale=True, disable=not progress) as bar:
        for case in selected:
            bar.set_postfix_str(case.name)
            results[case.name] = run_case(case, size, cartpole, bar)
            plot_case(results[case.name], out / f"{case.name}.png")
    if cartpole is not None:
        cartpole[1].close()
    summary: dict[str, Any] = {"size": size_name, "size_settings": dataclasses.asdict(size), "cases": results}
    if tables:
        from improper_ros.experiments.paper_tables import delay_table, falls_table

        summary["delay_table"] = delay_table(size.delay_trials)
        tiny = size_name == "tiny"
        summary["falls_table"] = falls_table(size.cartpole_trials, 300 if tiny else 150_000, 50 if tiny else 500)
    summary["seconds"] = time.perf_counter() - began
    write_report(summary, out)
    return summary
