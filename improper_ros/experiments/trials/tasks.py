"""One unit of work, as data: a named function of the package and its keyword arguments.

A task is frozen (a function path, sorted keyword arguments, how its result is stored) so it pickles
to any worker and hashes to a cache key. A worker builds what a task needs itself, so the result
depends on the task alone, never on which worker ran it or what it ran before. The engine knows
nothing of any experiment: an experiment makes its tasks (e.g. experiments.paper.trial_tasks).

`result` says how the cache stores the value: "json" (any JSON-able value), or "module:Class" naming
a class with to_arrays() -> dict of numpy arrays and a from_arrays(arrays) classmethod that
validates what it reads (an .npz entry, no pickles).
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import time
from dataclasses import dataclass, field
from typing import Any

JSON = "json"


@dataclass(frozen=True)
class Task:
    function: str  # "module:function" inside improper_ros
    arguments: tuple[tuple[str, Any], ...] = field(default=())  # keyword arguments, sorted by name
    name: str = ""  # for progress bars and cache file names (default: the function's name)
    result: str = JSON

    def __post_init__(self) -> None:
        for path in (self.function, *([] if self.result == JSON else [self.result])):
            if not path.startswith("improper_ros.") or path.count(":") != 1:
                raise ValueError(f"a task names 'improper_ros.<module>:<name>', not {path!r}")

    def key(self) -> str:
        """Content hash of everything that decides the result (the code's digest is the cache's job)."""
        spec = {"function": self.function, "arguments": [list(a) for a in self.arguments], "result": self.result}
        return hashlib.sha256(json.dumps(spec, sort_keys=True, default=_spec).encode()).hexdigest()[:32]

    @property
    def label(self) -> str:
        return self.name or self.function.rsplit(":", 1)[-1]


def call(function: str, name: str = "", result: str = JSON, **arguments: Any) -> Task:
    return Task(function, tuple(sorted(arguments.items())), name, result)


def named(path: str) -> Any:
    """The object at 'module:name'."""
    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


def _spec(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    return str(value)


@dataclass
class Outcome:
    """A task's result, with the worker's wall and CPU seconds (timings are never part of a result)."""

    value: Any
    seconds: float
    cpu_seconds: float


def run(task: Task) -> Outcome:
    """Run one task here (in whichever process the engine chose)."""
    began, cpu_began = time.perf_counter(), time.process_time()
    value = named(task.function)(**dict(task.arguments))
    return Outcome(value, time.perf_counter() - began, time.process_time() - cpu_began)
