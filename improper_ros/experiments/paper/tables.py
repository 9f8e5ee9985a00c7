"""The paper's two tables, path-graph mean packet delays and cartpole falls, and the path graph's analysis, as
plans of trial-engine tasks of the size of a paper trial.

Falls: the cartpole table at both operating points (cartpole_operating_points.py),
the paper's own values beside them, and optionally the rule's search that
picked the paper point's Delta. Per point, the learning and the single-gain rows' episodes (in chunks)
run side by side, the learned row after the learning (cartpole_table_pieces.py); the search scans its
chunks of seeds side by side (delta_rule.py).

Delays: each base controller alone on the 4-queue path graph at rates 0.495,
mean delay by Little's law = mean total backlog / total arrival rate. The
paper (200 trials) does not give horizon or buffer; these are parameters,
and the MER row is given with both tie-breaking rules. One task per trial.

Path-graph analysis (path4_analysis.py): its paired rollouts in chunks of pairs.

A plan gives its stages (experiments.trials.engine.Stage) and makes its table from their outcomes, in
the same order; the tables are those of a sequential run.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, Protocol

import numpy as np

from improper_ros.experiments.paper import cartpole_table_pieces as pieces
from improper_ros.experiments.paper import trial_tasks
from improper_ros.experiments.paper.cartpole_table import PAPER_TABLE_VALUES
from improper_ros.experiments.paper.cases import PATH4_CONTROLLERS, PaperCase
from improper_ros.experiments.paper.delta_rule import search_chunks, search_from
from improper_ros.experiments.paper.path4_analysis import analysis_from, mixtures, rollout_settings
from improper_ros.experiments.trials.engine import Stage
from improper_ros.experiments.trials.tasks import Outcome, Task, call

PIECES = "improper_ros.experiments.paper.cartpole_table_pieces"
PAIRS_CHUNK = 25  # paired rollouts per task of the path-graph analysis

Done = list[tuple[list[Outcome], list[Outcome]]]  # per stage: its tasks' outcomes, its follow-ups'


class TablePlan(Protocol):
    name: str  # the table's key in the summary

    def stages(self) -> list[Stage]: ...

    def result(self, done: Done) -> Any:
        """The table from each stage's outcomes, in stages()' order."""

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
    return [trial_tasks.trial(dataclasses.replace(row_case, controllers=(row.split(" ")[0],)), "fixed:1", "default",
                              slots, 20_000 + seed * 1_009 + trial_index)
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


class DelayPlan:
    name = "delay_table"

    def __init__(self, trials: int, seed: int) -> None:
        self.trials, self.seed = trials, seed

    def stages(self) -> list[Stage]:
        return [Stage(delay_tasks(self.trials, seed=self.seed))]

    def result(self, done: Done) -> dict[str, Any]:
        return delay_table_from(self.trials, [o.value for o in done[0][0]], seed=self.seed)


class FallsPlan:
    """The falls table at both operating points, and with `search_delta` the delta rule's search."""

    name = "falls_table"
    points = ("paper", "harsh")

    def __init__(self, trials: int, learning_steps: int, max_steps: int = 500, search_delta: bool = False,
                 seed: int = 0) -> None:
        self.trials, self.max_steps, self.search_delta = trials, max_steps, search_delta
        self.settings = {"trials": trials, "learning_steps": learning_steps, "max_steps": max_steps, "seed": seed}

    def stages(self) -> list[Stage]:
        found = []
        for point in self.points:
            rows = [call(f"{PIECES}:episodes", name=f"falls/{point}/{row}/trials {first}", point=point, row=row,
                         first=first, count=count, **self.settings)
                    for row in pieces.SINGLE_GAIN_ROWS for first, count in pieces.chunks(self.trials)]
            learning = call(f"{PIECES}:learning", name=f"falls/{point}/learning", point=point, **self.settings)
            found.append(Stage([learning, *rows], then=functools.partial(self._learned_row, point)))
        if self.search_delta:
            found.append(Stage([call("improper_ros.experiments.paper.delta_rule:scan_task",
                                     name=f"delta rule/std {std:g}/seeds {first}", std=std, first=first, count=count,
                                     max_steps=self.max_steps) for std, first, count in search_chunks()]))
        return found

    def _learned_row(self, point: str, outcomes: list[Outcome]) -> list[Task]:
        probabilities = tuple(outcomes[0].value["probabilities"])
        return [call(f"{PIECES}:episodes", name=f"falls/{point}/learned", point=point, row="learned", first=0,
                     count=self.trials, probabilities=probabilities, **self.settings)]

    def result(self, done: Done) -> dict[str, Any]:
        """The paper point's table at the top level (rows, setup, learning), the harsh point's under "harsh",
        the paper's values under "paper_values", and the delta rule's search when it ran."""
        chunks = len(pieces.chunks(self.trials))
        tables = []
        for first, second in done[:len(self.points)]:
            rows = {row: [o.value for o in first[1 + k * chunks:1 + (k + 1) * chunks]]
                    for k, row in enumerate(pieces.SINGLE_GAIN_ROWS)}
            rows["learned"] = [second[0].value]
            joined = pieces.table(first[0].value, rows)
            tables.append({"rows": {k: joined[k] for k in ("K1", "K2", "learned", "K_opt")},
                           "setup": joined["setup"], "learning": joined["learning"]})
        table = {**tables[0], "harsh": tables[1], "paper_values": PAPER_TABLE_VALUES}
        if self.search_delta:
            table["delta_search"] = search_from([o.value for o in done[len(self.points)][0]])
        return table


class Path4AnalysisPlan:
    """path4_analysis.mer_vs_max_weight, its paired rollouts in chunks of PAIRS_CHUNK pairs per policy."""

    name = "path4_analysis"

    def __init__(self, case: PaperCase, pairs: int, seed: int = 0, p_low: float = 0.1) -> None:
        self.case, self.pairs, self.seed, self.p_low = case, pairs, seed, p_low
        self.length, self.discount = rollout_settings(case)
        self.chunks = [(first, min(PAIRS_CHUNK, pairs - first)) for first in range(0, pairs, PAIRS_CHUNK)]

    def stages(self) -> list[Stage]:
        return [Stage([call("improper_ros.experiments.paper.path4_analysis:returns",
                            name=f"path4 analysis/{policy}/pairs {first}", case=self.case, p_mer=p_mer, first=first,
                            pairs=count, length=self.length, discount=self.discount, seed=self.seed)
                       for policy, p_mer in mixtures(self.p_low).items() for first, count in self.chunks])]

    def result(self, done: Done) -> dict[str, Any]:
        outcomes = iter(done[0][0])
        found = {policy: [r for _ in self.chunks for r in next(outcomes).value] for policy in mixtures(self.p_low)}
        return analysis_from(self.pairs, self.length, self.discount, self.p_low, found)
