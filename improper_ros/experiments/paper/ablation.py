"""What each deviation of the robust variant from the paper's ACIL buys, measured (`make bench`).

Rows: the robust default; each robust add-on removed alone; each of the robust default's other
readings of what the paper leaves open switched to the paper's (w_0 = 0 every cycle, restarts to
rho); the paper variant under both feature readings (phi = s / buffer, phi = s). Cases: the two
queues at (0.4, 0.4) from pi(serve 0) = 0.8 and at (0.4, 0.3) from 0.2, and the LQF corner
(0.35, 0.35) with {serve 0, serve 1, LQF} from the uniform mixture, whose best fixed mixture is
LQF alone. Per row and case, over `seeds` seeds (the same seeds for every row):

- steps until pi enters the 0.05 band of pi* and stays in it to the end of the run
  (evaluate.convergence.enter_and_hold), median over seeds; a median of seeds that never got
  there is reported as "> budget" (a lower bound);
- the tail backlog (mean over the last 20 % of the run) relative to the best fixed mixture's on the
  same seeds and arrivals (common random numbers), mean over seeds.

The paper variant gets a longer budget than the robust rows; both budgets are in the JSON.
"""

from __future__ import annotations

import math
import multiprocessing
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from tqdm import tqdm

from improper_ros.core.acil_addons import ADDON_NAMES
from improper_ros.core.acil_variants import build_acil
from improper_ros.core.baselines import FixedMixture
from improper_ros.envs.queues import QueueNetworkConfig
from improper_ros.evaluate.convergence import LATE, TOLERANCE, enter_and_hold, format_steps, median_steps
from improper_ros.experiments.paper.queue_experiment import best_fixed_two_queue
from improper_ros.experiments.paper.queue_run import run_queue
from improper_ros.experiments.paper.stats import tail_mean


@dataclass(frozen=True)
class AblationCase:
    name: str
    rates: tuple[float, ...]
    controllers: tuple[str, ...]
    start: tuple[float, ...]  # the initial mixture
    target: tuple[float, ...]  # pi*, the best fixed mixture
    steps: int  # run length of the robust rows


def _two_queue(name: str, rates: tuple[float, float], start: float) -> AblationCase:
    best = best_fixed_two_queue(rates)
    assert best is not None
    return AblationCase(name, rates, ("serve:0", "serve:1"), (start, 1 - start), (best, 1 - best), 20_000)


CASES = (
    _two_queue("(0.4, 0.4) from pi = 0.8", (0.4, 0.4), 0.8),
    _two_queue("(0.4, 0.3) from pi = 0.2", (0.4, 0.3), 0.2),
    AblationCase("LQF corner (0.35, 0.35) from uniform", (0.35, 0.35), ("serve:0", "serve:1", "lqf"),
                 (1 / 3, 1 / 3, 1 / 3), (0.0, 0.0, 1.0), 40_000),
)
_WITHOUT = {name: [other for other in ADDON_NAMES if other != name] for name in ADDON_NAMES}
ROWS: dict[str, dict[str, Any]] = {
    "robust (all add-ons)": {},
    **{f"robust without {name}": {"robust_addons": _WITHOUT[name]} for name in ADDON_NAMES},
    "robust, critic_init zero (w_0 = 0 every cycle)": {"critic_init": "zero"},
    "robust, restart rho (actor's s' ~ P_bar)": {"restart": "rho"},
    "paper, phi = s / buffer": {"variant": "paper"},
    "paper, phi = s": {"variant": "paper", "features": "identity"},
}


def _run(job: tuple[str | None, int, int, int]) -> tuple[str | None, int, int, int, int | None, float]:
    """(row, case index, seed, steps, steps to the band, tail backlog); row None: the best fixed mixture."""
    row, case_index, seed, steps = job
    case = CASES[case_index]
    network = QueueNetworkConfig(rates=case.rates)
    if row is None:
        fixed = run_queue(network, case.controllers, lambda m, d: FixedMixture(list(case.target), m), steps, seed,
                          record_every=steps)
        return row, case_index, seed, steps, None, tail_mean(fixed.costs)
    settings = {**ROWS[row], "theta_init": [math.log(p) for p in case.start]}
    learned = run_queue(network, case.controllers, lambda m, d: build_acil("nac", m, d, settings), steps, seed,
                        record_every=max(100, steps // 2000))
    hit = enter_and_hold(learned.steps, learned.probabilities, case.target).hit
    return row, case_index, seed, steps, hit, tail_mean(learned.costs)


def run_ablation(seeds: int = 10, paper_budget: int = 1_000_000, rows: Sequence[str] | None = None,
                 processes: int = 2, progress: bool = True) -> dict[str, Any]:
    """Every row x case x seed; the JSON-ready summary (budgets, per-seed hits, medians, ratios)."""
    rows = list(rows or ROWS)
    unknown = sorted(set(rows) - set(ROWS))
    if unknown:
        raise ValueError(f"unknown ablation rows {unknown}")

    def budget(row: str, case: AblationCase) -> int:
        return paper_budget if ROWS[row].get("variant") == "paper" else case.steps

    runs = {(row, c, seed, budget(row, case)) for row in rows for c, case in enumerate(CASES) for seed in range(seeds)}
    references = {(None, c, seed, steps) for _, c, seed, steps in runs}  # one per length, shared by the rows
    jobs = sorted(runs | references, key=lambda job: (-job[3], str(job[0])))  # longest first: no idle tail
    done: dict[tuple, tuple[int | None, float]] = {}
    with tqdm(total=sum(j[3] for j in jobs), desc="ablation", unit="step", unit_scale=True,
              disable=not progress) as bar:
        pool = multiprocessing.get_context("spawn").Pool(processes) if processes > 1 else None
        try:
            pool_map: Callable = pool.imap_unordered if pool is not None else map
            for row, c, seed, steps, hit, tail in pool_map(_run, jobs):
                done[(row, c, seed, steps)] = (hit, tail)
                bar.update(steps)
        finally:
            if pool is not None:
                pool.close()
                pool.join()
    table: dict[str, Any] = {}
    for row in rows:
        table[row] = {"settings": ROWS[row], "cases": {}}
        for c, case in enumerate(CASES):
            steps = budget(row, case)
            hits = [done[(row, c, seed, steps)][0] for seed in range(seeds)]
            learned = np.mean([done[(row, c, seed, steps)][1] for seed in range(seeds)])
            fixed = np.mean([done[(None, c, seed, steps)][1] for seed in range(seeds)])
            table[row]["cases"][case.name] = {
                "budget": steps, "hits": hits, "median": median_steps(hits),
                "reached": sum(h is not None for h in hits), "tail_ratio": float(learned / fixed),
                "restarts": ROWS[row].get("variant") == "paper" or ROWS[row].get("restart") == "rho",
            }
    return {"seeds": seeds, "paper_budget": paper_budget, "cases": [asdict(case) for case in CASES],
            "rows": table}


HOLD_RULE = (
    f"Steps: from the start until pi enters the band max_m |pi(m) - pi*(m)| < {TOLERANCE:g} and stays in it to the "
    f"end of the run (evaluate.convergence.enter_and_hold; an entry in the run's last {LATE:.0%} is not credited), "
    "median over the seeds; '> B' is the run length B when the median seed never got there (a lower bound), with the "
    "seeds that did in brackets. Tail: mean "
    "backlog over the last 20 % of the run relative to the best fixed mixture's on the same seeds and arrivals "
    "(< 1 is better than the best fixed mixture). * A row with restarts to rho (the paper's P_bar) empties the "
    "queues now and then, so its backlog is not one a continuing system could have: compare its steps, not "
    "its tail."
)


def ablation_lines(summary: dict[str, Any]) -> list[str]:
    """The table as markdown, from run_ablation's JSON."""
    names = [case["name"] for case in summary["cases"]]
    lines = ["| variant | " + " | ".join(f"{n}: steps | tail" for n in names) + " |",
             "|---|" + "---|---|" * len(names)]
    for row, result in summary["rows"].items():
        cells = []
        for name in names:
            cell = result["cases"][name]
            steps = format_steps(cell["median"], cell["budget"])
            star = "*" if cell["restarts"] else ""
            cells += [f"{steps} ({cell['reached']}/{len(cell['hits'])})", f"{cell['tail_ratio']:.3f}{star}"]
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    return [*lines, "", f"{summary['seeds']} seeds per cell; robust rows run "
            + ", ".join(f"{c['steps']:,} steps ({c['name']})" for c in summary["cases"])
            + f"; paper rows {summary['paper_budget']:,} steps. {HOLD_RULE}"]
