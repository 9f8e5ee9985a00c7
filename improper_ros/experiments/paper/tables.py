"""The paper's two tables: path-graph mean packet delays and cartpole falls.

Falls: the cartpole table at both operating points (cartpole_operating_points.py),
the paper's own values beside them, and optionally the rule's search that
picked the paper point's Delta.

Delays: each base controller alone on the 4-queue path graph at rates 0.495,
mean delay by Little's law = mean total backlog / total arrival rate. The
paper (200 trials) does not give horizon or buffer; these are parameters,
and the MER row is given with both tie-breaking rules.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from improper_ros.experiments.paper.cartpole_table import PAPER_TABLE_VALUES, CartpoleExperimentConfig, run_table
from improper_ros.experiments.paper.cases import PATH4_CONTROLLERS, PaperCase
from improper_ros.experiments.trials import tasks
from improper_ros.experiments.trials.tasks import Task

PAPER_DELAYS = {"max_weight": 22.11, "mer": 20.96, "serve:0+2": 80.10, "serve:1+3": 80.22, "serve:0+3": 80.13}

DELAY_CASE = PaperCase(
    name="path4_delays", title="path graph delays", figure="Table 2", family="fixed", env="queue",
    network="path4", controllers=PATH4_CONTROLLERS, target=(), rates=(0.495,) * 4, steps=5_000,
    buffer=80, tie_break="max_weight", record_every=5_000,
)


def _delay_rows(case: PaperCase) -> dict[str, PaperCase]:
    rows = {c: case for c in PATH4_CONTROLLERS}
    rows["mer (random ties)"] = dataclasses.replace(case, tie_break="random")
    return rows


def delay_tasks(trials: int, slots: int = 5_000, buffer: int = 80, seed: int = 0) -> list[Task]:
    """Each row's trials: the row's controller alone for `slots` slots."""
    case = dataclasses.replace(DELAY_CASE, buffer=buffer)
    return [tasks.trial(dataclasses.replace(row_case, controllers=(row.split(" ")[0],)), "fixed:1", "default", slots,
                        20_000 + seed * 1_009 + trial_index)
            for row, row_case in _delay_rows(case).items() for trial_index in range(trials)]


def delay_table_from(trials: int, results: list[Any], slots: int = 5_000, buffer: int = 80,
                     seed: int = 0) -> dict[str, Any]:
    """The delay table from delay_tasks' trials (same order); delay by Little's law."""
    case = dataclasses.replace(DELAY_CASE, buffer=buffer)
    rows = {}
    for k, row in enumerate(_delay_rows(case)):
        delays = [t.costs.mean() / sum(case.rates) for t in results[k * trials:(k + 1) * trials]]
        rows[row] = {"mean": float(np.mean(delays)), "std": float(np.std(delays)),
                     "stderr": float(np.std(delays) / np.sqrt(len(delays)))}
    return {"settings": {"trials": trials, "slots": slots, "buffer": buffer, "rates": list(case.rates),
                         "tie_break": "max_weight (MER row also with random)",
                         "delay": f"Little: backlog / {sum(case.rates):g}"},
            "rows": rows, "paper": PAPER_DELAYS}


def falls_experiment(point: str, trials: int, learning_steps: int, max_steps: int, seed: int = 0) -> dict[str, Any]:
    """The falls table at one operating point: rows, setup and learning of run_table."""
    config = CartpoleExperimentConfig.at(point, trials=trials, learning_steps=learning_steps, max_steps=max_steps,
                                         seed=seed)
    result = run_table(config, progress=False)
    return {"rows": {k: result[k] for k in ("K1", "K2", "learned", "K_opt")}, "setup": result["setup"],
            "learning": result["learning"]}


def falls_tasks(trials: int, learning_steps: int, max_steps: int = 500, search_delta: bool = False,
                seed: int = 0) -> list[Task]:
    """The falls table at both operating points and, when search_delta, the delta rule's search."""
    found = [tasks.call("improper_ros.experiments.paper.tables:falls_experiment", point=point, trials=trials,
                        learning_steps=learning_steps, max_steps=max_steps, seed=seed) for point in ("paper", "harsh")]
    if search_delta:
        found.append(tasks.call("improper_ros.experiments.paper.delta_rule:search_delta", max_steps=max_steps))
    return found


def falls_table_from(results: list[Any]) -> dict[str, Any]:
    """The paper point's table at the top level (rows, setup, learning), the harsh point's under "harsh",
    the paper's values under "paper_values", and the delta rule's search when it ran."""
    table = dict(results[0])
    table["harsh"] = results[1]
    table["paper_values"] = PAPER_TABLE_VALUES
    if len(results) > 2:
        table["delta_search"] = results[2]
    return table
