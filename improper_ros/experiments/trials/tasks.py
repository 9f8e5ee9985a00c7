"""One unit of work of an experiment, as data: what to run and with which seed.

A task is a frozen description (a case, an algorithm, a variant, a length and a seed, or a named
function and its keyword arguments) so it pickles to any worker and hashes to a cache key. A worker
builds what a task needs itself (the pybullet cartpole once per process), so the result depends on
the task alone, never on which worker ran it or what it ran before.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib
import json
import time
from dataclasses import dataclass, field
from typing import Any

from improper_ros.experiments.paper.cases import PaperCase

# kinds of task: a learner trial (runner.run_trial), a paper-variant trial (pipeline.paper_trial) and a
# call of a named function of the package that returns JSON-able data (a table, an analysis)
KINDS = ("trial", "paper", "call")


@dataclass(frozen=True)
class Task:
    kind: str
    case: PaperCase | None = None
    algorithm: str = ""
    variant: str = "default"
    steps: int = 0
    seed: int = 0
    schedule_steps: int | None = None
    function: str = ""  # kind "call": "module:function" inside improper_ros
    arguments: tuple[tuple[str, Any], ...] = field(default=())  # kind "call": keyword arguments, sorted
    settings: tuple[tuple[str, Any], ...] = field(default=())  # kind "trial": learner settings on the case's

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"task kind {self.kind!r} is not one of {', '.join(KINDS)}")
        if self.kind == "call" and not self.function.startswith("improper_ros."):
            raise ValueError(f"a call task runs functions of improper_ros only, not {self.function!r}")

    def key(self) -> str:
        """Content hash of everything that decides the result (the code's digest is the cache's job)."""
        spec = {"kind": self.kind, "case": dataclasses.asdict(self.case) if self.case else None,
                "algorithm": self.algorithm, "variant": self.variant, "steps": self.steps, "seed": self.seed,
                "schedule_steps": self.schedule_steps, "function": self.function,
                "arguments": [list(a) for a in self.arguments], "settings": [list(a) for a in self.settings]}
        return hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()[:32]

    @property
    def label(self) -> str:
        if self.kind == "call":
            return self.function.rsplit(":", 1)[-1]
        return f"{self.case.name if self.case else '?'}/{self.algorithm}/{self.variant}/seed {self.seed}"


def trial(case: PaperCase, algorithm: str, variant: str, steps: int, seed: int,
          schedule_steps: int | None = None, settings: dict[str, Any] | None = None) -> Task:
    return Task("trial", case, algorithm, variant, steps, seed, schedule_steps,
                settings=tuple(sorted((settings or {}).items())))


def paper(case: PaperCase, steps: int, seed: int) -> Task:
    return Task("paper", case, case.family, "paper", steps, seed)


def call(function: str, **arguments: Any) -> Task:
    return Task("call", function=function, arguments=tuple(sorted(arguments.items())))


@dataclass
class Outcome:
    """A task's result, with the worker's wall and CPU seconds (timings are never part of a result)."""

    value: Any
    seconds: float
    cpu_seconds: float


@functools.lru_cache(maxsize=1)
def cartpole_setup() -> tuple[dict[str, Any], Any]:
    """The pybullet cartpole and the paper point's gains, built once per worker process."""
    from improper_ros.experiments.paper.pipeline import cartpole_setup as build

    return build()


def run(task: Task) -> Outcome:
    """Run one task here (in whichever process the engine chose)."""
    began, cpu_began = time.perf_counter(), time.process_time()
    value = _run(task)
    return Outcome(value, time.perf_counter() - began, time.process_time() - cpu_began)


def _run(task: Task) -> Any:
    if task.kind == "call":
        module, name = task.function.split(":")
        return getattr(importlib.import_module(module), name)(**dict(task.arguments))
    assert task.case is not None
    cartpole = cartpole_setup() if task.case.env == "cartpole" else None
    if task.kind == "paper":
        from improper_ros.experiments.paper.pipeline import paper_trial

        return paper_trial(task.case, task.steps, task.seed, cartpole)
    from improper_ros.experiments.paper.runner import run_trial

    return run_trial(task.case, task.algorithm, task.variant, task.steps, task.seed,
                     schedule_steps=task.schedule_steps, cartpole=cartpole, settings=dict(task.settings))
