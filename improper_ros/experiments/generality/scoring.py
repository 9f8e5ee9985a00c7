"""The suite's scoring rules, as pure functions of the judged results (lists over seeds of the judges' dicts).

- Best fixed mixture, out of sample (leave one out): for seed s, the fixed mixture picked on all
  the other seeds (fewest mean departures where the judge counts them, then the highest mean value)
  is scored on seed s. The best base policy alone is picked the same way among the base policies.
  The in-sample figure (each seed's best on its own draws, as the old robot bench picked) is kept
  beside it, to show how much an in-sample pick flatters.
- Normalised scale: 0 is the worse base policy (the lowest median value of the base policies alone),
  1 the median over seeds of the out-of-sample best fixed mixture. A policy's score is its median
  value on that scale (the scale is affine, so this is the median of the per-seed scores).
- A learner is reported at its start (checkpoint 0) and at its end (the last checkpoint); the steps
  to a target are the first checkpoint from which the median over seeds stays at or above it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

TARGET = 0.95  # normalised score a learner is asked to reach and hold

Results = list[dict[str, Any]]  # one judged dict per seed


def selection_key(results: Results) -> tuple[float, float]:
    """Lower is better: mean departures (0 where not counted), then minus the mean value."""
    return (float(np.mean([r.get("departures", 0) for r in results])), -float(np.mean([r["value"] for r in results])))


def pick(candidates: Sequence[Results], seeds: Sequence[int]) -> int:
    """The index of the best candidate on these seeds (positions in each candidate's list)."""
    return min(range(len(candidates)), key=lambda i: selection_key([candidates[i][s] for s in seeds]))


def leave_one_out(candidates: Sequence[Results]) -> list[int]:
    """Per seed, the candidate picked on every other seed."""
    seeds = len(candidates[0])
    if seeds < 2:
        raise ValueError("an out-of-sample pick needs at least two seeds")
    return [pick(candidates, [t for t in range(seeds) if t != s]) for s in range(seeds)]


def median_of(results: Results, key: str = "value") -> float:
    values = [r[key] for r in results if r.get(key) is not None]
    return float(np.median(values)) if values else math.nan


def metric_medians(results: Results) -> dict[str, float]:
    keys = sorted({k for r in results for k, v in r.items() if isinstance(v, int | float)})
    return {k: median_of(results, k) for k in keys}


def normaliser(worst: float, best: float) -> Callable[[float], float]:
    span = best - worst
    return lambda value: (value - worst) / span if span > 0 else math.nan


def steps_to(steps: Sequence[int], curve: Sequence[float], reached: Callable[[float], bool]) -> int | None:
    """The first checkpoint from which every later point of `curve` is reached; None if the end is not."""
    first = None
    for step, point in zip(steps, curve, strict=True):
        first = (step if first is None else first) if reached(point) else None
    return first


def learner_summary(runs: list[dict[str, Any]], score: Callable[[float], float]) -> dict[str, Any]:
    """Start, end and curve (medians over seeds) of a learner's runs (each: steps, results per checkpoint)."""
    steps = runs[0]["steps"]
    per_checkpoint = [[run["results"][k] for run in runs] for k in range(len(steps))]
    curve = [score(median_of(results)) for results in per_checkpoint]
    return {"steps": steps, "curve": curve, "start": curve[0], "final": curve[-1],
            "start_metrics": metric_medians(per_checkpoint[0]), "final_metrics": metric_medians(per_checkpoint[-1]),
            "curve_metrics": [metric_medians(results) for results in per_checkpoint],
            "steps_to_target": steps_to(steps, curve, lambda point: point >= TARGET)}


def summarise(fixed: list[dict[str, Any]], learners: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """The task's table: base policies, uniform, best fixed (out of sample, and in sample to compare), learners.

    fixed: [{"probabilities": p, "results": per seed}], with every base policy alone (one-hot p) among them.
    """
    base = [i for i, entry in enumerate(fixed) if max(entry["probabilities"]) == 1.0]
    candidates = [entry["results"] for entry in fixed]
    seeds = len(candidates[0])
    picks = leave_one_out(candidates)
    best_fixed = [candidates[i][s] for s, i in enumerate(picks)]
    base_picks = [base[j] for j in leave_one_out([candidates[i] for i in base])]
    best_base = [candidates[i][s] for s, i in enumerate(base_picks)]
    worst = min(base, key=lambda i: median_of(candidates[i]))
    score = normaliser(median_of(candidates[worst]), median_of(best_fixed))
    m = len(fixed[0]["probabilities"])
    uniform = next((i for i, entry in enumerate(fixed) if np.allclose(entry["probabilities"], 1.0 / m)), None)
    own = [pick(candidates, [s]) for s in range(seeds)]  # picked on the seed it is scored on: flatters

    def row(results: Results) -> dict[str, Any]:
        return {"score": score(median_of(results)), "metrics": metric_medians(results)}

    controller = {i: int(np.argmax(fixed[i]["probabilities"])) for i in base}
    return {
        "base": {str(controller[i]): row(candidates[i]) for i in base},  # by controller index
        "worst_base": controller[worst], "uniform": None if uniform is None else row(candidates[uniform]),
        "best_base": row(best_base), "best_base_picks": [fixed[i]["probabilities"] for i in base_picks],
        "best_fixed": row(best_fixed), "best_fixed_picks": [fixed[i]["probabilities"] for i in picks],
        "best_fixed_in_sample": row([candidates[i][s] for s, i in enumerate(own)]),
        "learners": {label: learner_summary(runs, score) for label, runs in learners.items()},
    }
