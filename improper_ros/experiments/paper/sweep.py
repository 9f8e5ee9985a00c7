"""A user's sweep: learner settings x seeds x cases, as trials on the engine.

A grid (YAML file or mapping):

    cases: [nac_equal_rates, nac_unequal_rates]    # paper cases (`improper-ros experiment paper --help`)
    algorithms: [nac, ac]                          # default [nac]
    variant: default                               # or paper
    steps: 20000                                   # per trial (default: the case's quick length)
    seeds: 5                                       # a count (seeds 0..4) or a list
    settings:                                      # each value a list: the grid is their product
      actor_step_size: [0.05, 0.1]
      discount: [0.9, 0.99]

Each cell (case, algorithm, settings) runs every seed; a cell's score is the median over its seeds of
the case's score (tail mean cost; the exact V(s_1) for the chain) and of the steps until the mixture
entered the 0.05 band of the case's pi* and held it. Cells come back in grid order.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from improper_ros.evaluate.convergence import enter_and_hold, median_steps
from improper_ros.experiments.paper import trial_tasks
from improper_ros.experiments.paper.cases import CASES, SIZE_SETTINGS, PaperCase, case_steps
from improper_ros.experiments.trials.engine import Engine

GRID_KEYS = {"cases", "algorithms", "variant", "steps", "seeds", "settings"}
ALGORITHMS = ("nac", "ac", "spge", "exp3")


class SweepError(ValueError):
    """A grid that cannot run; the message names the key."""


@dataclass(frozen=True)
class Sweep:
    cases: tuple[str, ...]
    algorithms: tuple[str, ...] = ("nac",)
    variant: str = "default"
    steps: int | None = None
    seeds: tuple[int, ...] = (0, 1, 2)
    settings: dict[str, list[Any]] = field(default_factory=dict)

    @classmethod
    def from_mapping(cls, grid: Mapping[str, Any]) -> Sweep:
        if not isinstance(grid, Mapping):
            raise SweepError(f"a grid is a mapping of {', '.join(sorted(GRID_KEYS))}, not {type(grid).__name__}")
        unknown = set(grid) - GRID_KEYS
        if unknown:
            raise SweepError(f"unknown grid keys {sorted(unknown)}; allowed: {sorted(GRID_KEYS)}")
        seeds = grid.get("seeds", 3)
        seeds = tuple(range(seeds)) if isinstance(seeds, int) and not isinstance(seeds, bool) else seeds
        if not isinstance(seeds, list | tuple) or not seeds or not all(isinstance(s, int) for s in seeds):
            raise SweepError(f"seeds = {grid.get('seeds')!r}: a positive count or a list of integers")
        settings = grid.get("settings") or {}
        if not isinstance(settings, Mapping) or not all(isinstance(v, list) and v for v in settings.values()):
            raise SweepError("settings: a mapping of setting name -> non-empty list of values")
        cases = grid.get("cases")
        if not isinstance(cases, list) or not cases:
            raise SweepError("cases: a non-empty list of paper case names")
        sweep = cls(tuple(cases), tuple(grid.get("algorithms", ["nac"])), str(grid.get("variant", "default")),
                    grid.get("steps"), tuple(seeds), {str(k): list(v) for k, v in settings.items()})
        sweep.validate()
        return sweep

    def validate(self) -> None:
        names = {c.name for c in CASES}
        for name in self.cases:
            if name not in names:
                raise SweepError(f"cases: {name!r} is not a paper case; allowed: {', '.join(sorted(names))}")
        for algorithm in self.algorithms:
            if algorithm not in ALGORITHMS:
                raise SweepError(f"algorithms: {algorithm!r}; allowed: {', '.join(ALGORITHMS)}")
        if self.variant not in ("default", "paper"):
            raise SweepError(f"variant: {self.variant!r}; allowed: default, paper")
        if self.steps is not None and (not isinstance(self.steps, int) or self.steps <= 0):
            raise SweepError(f"steps = {self.steps!r}: a positive integer")

    def cells(self) -> list[tuple[PaperCase, str, dict[str, Any]]]:
        by_name = {c.name: c for c in CASES}
        keys = sorted(self.settings)
        values = itertools.product(*(self.settings[k] for k in keys))
        combos = [dict(zip(keys, combo, strict=True)) for combo in values]
        return [(by_name[c], a, combo) for c in self.cases for a in self.algorithms for combo in combos]


def _check_cell(case: PaperCase, algorithm: str, variant: str, settings: dict[str, Any]) -> None:
    """Build the cell's learner once here, so a bad setting stops the sweep before any trial runs."""
    from improper_ros.experiments.paper.envs import make_env
    from improper_ros.experiments.paper.runner import make_learner

    if case.env == "cartpole":
        return  # building the pybullet env only to check settings is not worth it; the trial reports it
    env = make_env(case, 1, 0, None)
    try:
        make_learner(algorithm, variant, case, 0, env.state_dim, settings)
    except (TypeError, ValueError) as error:
        raise SweepError(f"{case.name}/{algorithm} with {settings}: {error}") from error


def _score(case: PaperCase, trial: Any) -> float:
    from improper_ros.experiments.paper.baselines import score_trial

    return float(score_trial(case, trial))


def run_sweep(grid: Sweep | Mapping[str, Any], workers: int | None = None, scheduler: str | None = None,
              cache: Path | None = None, progress: bool = True) -> dict[str, Any]:
    """Every cell of the grid over its seeds on the engine; cells in grid order, medians over seeds."""
    sweep = grid if isinstance(grid, Sweep) else Sweep.from_mapping(grid)
    sweep.validate()
    cells = sweep.cells()
    for case, algorithm, settings in cells:
        _check_cell(case, algorithm, sweep.variant, settings)
    quick = SIZE_SETTINGS["quick"]
    jobs = [trial_tasks.trial(case, algorithm, sweep.variant, sweep.steps or case_steps(case, quick), seed,
                        settings=settings)
            for case, algorithm, settings in cells for seed in sweep.seeds]
    with Engine(workers, scheduler, cache, progress, desc="sweep") as engine:
        outcomes = engine.run(jobs)
        where, ran = engine.where, engine.ran
    rows = []
    n = len(sweep.seeds)
    for k, (case, algorithm, settings) in enumerate(cells):
        trials = [o.value for o in outcomes[k * n:(k + 1) * n]]
        phase = case.phases(trials[0].steps[-1])[-1]
        hits = [enter_and_hold(t.steps, t.probabilities, phase.target, phase.start, phase.end).hit for t in trials]
        scores = [_score(case, t) for t in trials]
        finals = np.stack([t.probabilities[-1] for t in trials])
        rows.append({"case": case.name, "algorithm": algorithm, "settings": settings, "seeds": list(sweep.seeds),
                     "score": float(np.median(scores)), "scores": scores,
                     "score_meaning": "V(s_1), higher is better" if case.env == "chain" else
                                      "tail mean cost, lower is better",
                     "steps_to_band": median_steps(hits), "hits": hits,
                     "final_probabilities": np.median(finals, axis=0).tolist(), "target": list(phase.target)})
    return {"grid": {"cases": list(sweep.cases), "algorithms": list(sweep.algorithms), "variant": sweep.variant,
                     "steps": sweep.steps, "seeds": list(sweep.seeds), "settings": sweep.settings},
            "cells": rows, "engine": {"where": where, "trials": len(jobs), "ran": ran}}


def table_lines(result: dict[str, Any]) -> list[str]:
    """The sweep as a markdown table, one row per cell."""
    lines = ["| case | algorithm | settings | median score | median steps to band | final pi |",
             "|---|---|---|---|---|---|"]
    for row in result["cells"]:
        settings = ", ".join(f"{k}={v}" for k, v in row["settings"].items()) or "(case's)"
        steps = "not held" if row["steps_to_band"] is None else f"{int(row['steps_to_band']):,}"
        final = ", ".join(f"{p:.3f}" for p in row["final_probabilities"])
        lines.append(f"| {row['case']} | {row['algorithm']} | {settings} | {row['score']:.3f} | {steps} | ({final}) |")
    return lines
