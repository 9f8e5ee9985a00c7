"""Run tasks in this process, on local worker processes or on a Dask cluster; results in task order.

Dask distributed is the engine (not Ray): its scheduler and workers are plain processes started by
one pip package, `dask scheduler` / `dask worker ADDRESS` on any host, and a worker that dies has its
tasks run again elsewhere by the scheduler itself (distributed.scheduler.allowed-failures). The
engine adds two things: a cache of finished tasks (so a restarted run does only what is missing)
and results in the order the tasks were given, so aggregation never depends on completion order.

Every task goes to Dask under one key prefix (DASK_PREFIX), so the scheduler sees one large group of
independent tasks and queues them itself, handing the next one, by priority and then in the order
given, to whichever worker is free; tasks of many small groups would each be sent to a worker up front
on a guess of their length, and a long one could then wait behind another while a worker idles. The
local workers take one task at a time (worker-saturation 1.0).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

from tqdm import tqdm

from improper_ros.experiments.trials import tasks as task_module
from improper_ros.experiments.trials.cache import TrialCache, normalise
from improper_ros.experiments.trials.tasks import JSON, Outcome, Task

DASK_PREFIX = "trial"  # the Dask key of a task: "trial-<task key>"


class TaskFailed(RuntimeError):
    """A task raised: the message names the task."""


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


class Engine:
    """`workers` local processes (0: this process), or the Dask scheduler at `scheduler`.

    `cache`: a folder for finished tasks (None: no cache). Use as a context manager.
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None, cache: Path | None = None,
                 progress: bool = True, desc: str = "trials") -> None:
        self.workers = default_workers() if workers is None else workers
        if self.workers < 0:
            raise ValueError(f"workers = {self.workers}: a count of processes, 0 for this process")
        self.scheduler = scheduler
        self.cache = TrialCache(cache) if cache is not None else None
        self.bar = tqdm(total=0, desc=desc, unit="trial", disable=not progress, dynamic_ncols=True)
        self.ran = 0  # tasks computed by this engine (not taken from the cache)
        self.timings: dict[str, tuple[str, float]] = {}  # task key -> (label, worker seconds) of every outcome
        self._memo: dict[str, Outcome] = {}  # task key -> outcome: the same task twice runs once
        self._client: Any = None
        self._cluster: Any = None

    def __enter__(self) -> Engine:
        if self.scheduler is not None or self.workers > 0:
            import dask
            from distributed import Client, LocalCluster

            if self.scheduler is not None:
                self._client = Client(self.scheduler, set_as_default=True)
            else:
                # one single-threaded process per worker: the trials are pure-Python/numpy loops
                with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
                    self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                                 dashboard_address=None, silence_logs=logging.ERROR)
                self._client = Client(self._cluster, set_as_default=True)
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.bar.close()
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    @property
    def where(self) -> str:
        if self.scheduler is not None:
            return f"dask scheduler {self.scheduler}"
        return f"{self.workers} local worker process(es)" if self.workers else "this process"

    def run(self, tasks: Sequence[Task]) -> list[Outcome]:
        """Every task's outcome, in the order of `tasks`."""
        return self.run_stages([Stage(list(tasks))])[0][0]

    def run_stages(self, stages: Sequence[Stage]) -> list[tuple[list[Outcome], list[Outcome]]]:
        """Each stage's tasks, then the tasks its `then` makes of their outcomes, as soon as they are done.

        Returns, per stage, (outcomes of its tasks, outcomes of its follow-up tasks), each in task order. A
        stage's follow-ups start while other stages still run (no barrier), ahead of tasks not yet started.
        """
        runs = [_StageRun(stage) for stage in stages]
        self.bar.total += sum(len(stage.tasks) for stage in stages)
        self.bar.refresh()
        if self._client is None:
            for run in runs:
                run.first = [self._inline(task) for task in run.stage.tasks]
                follow = run.stage.then(run.first) if run.stage.then else []
                self.bar.total += len(follow)
                run.second = [self._inline(task) for task in follow]
            return [(run.first, run.second) for run in runs]
        return self._distributed(runs)

    def _cached(self, task: Task) -> Outcome | None:
        outcome = self.cache.get(task) if self.cache is not None else None
        if outcome is not None:
            self.timings[task.key()] = (task.label, outcome.seconds)
        return outcome

    def _finish(self, task: Task, outcome: Outcome) -> Outcome:
        if task.result == JSON:
            outcome = Outcome(normalise(outcome.value), outcome.seconds, outcome.cpu_seconds)
        if self.cache is not None:
            self.cache.put(task, outcome)
        self.timings[task.key()] = (task.label, outcome.seconds)
        self.ran += 1
        self.bar.set_postfix_str(task.label, refresh=False)
        return outcome

    def _inline(self, task: Task) -> Outcome:
        key = task.key()
        if key not in self._memo:
            cached = self._cached(task)
            self._memo[key] = cached if cached is not None else self._finish(task, _guarded(task))
        self.bar.update()
        return self._memo[key]

    def _distributed(self, runs: list[_StageRun]) -> list[tuple[list[Outcome], list[Outcome]]]:
        from distributed import as_completed

        waiting: dict[str, list[tuple[_StageRun, int, int]]] = {}  # task key -> (stage, level, position)
        tasks_by_key: dict[str, Task] = {}
        completed = as_completed()

        def schedule(run: _StageRun, level: int, tasks: list[Task]) -> None:
            outcomes: list[Outcome | None] = [None] * len(tasks)
            if level == 0:
                run.pending_first = outcomes
            else:
                run.pending_second = outcomes
            run.left[level] = len(tasks)
            for position, task in enumerate(tasks):
                key = task.key()
                if key in self._memo:
                    deliver(run, level, position, self._memo[key])
                    continue
                if key in waiting:
                    waiting[key].append((run, level, position))
                    continue
                cached = self._cached(task)
                if cached is not None:
                    self._memo[key] = cached
                    deliver(run, level, position, cached)
                    continue
                waiting[key] = [(run, level, position)]
                tasks_by_key[key] = task
                # follow-ups first: they are the long paper-variant trials that the run waits for at the end
                completed.add(self._client.submit(_guarded, task, key=f"{DASK_PREFIX}-{key}", pure=False,
                                                  priority=level))
            if not tasks:
                done_level(run, level)

        def deliver(run: _StageRun, level: int, position: int, outcome: Outcome) -> None:
            (run.pending_first if level == 0 else run.pending_second)[position] = outcome
            run.left[level] -= 1
            self.bar.update()
            if run.left[level] == 0:
                done_level(run, level)

        def done_level(run: _StageRun, level: int) -> None:
            if level == 0:
                run.first = list(run.pending_first)
                follow = run.stage.then(run.first) if run.stage.then else []
                self.bar.total += len(follow)
                self.bar.refresh()
                schedule(run, 1, follow)
            else:
                run.second = list(run.pending_second)

        for run in runs:
            schedule(run, 0, run.stage.tasks)
        for future in completed:
            key = future.key.rsplit("-", 1)[1]
            outcome = self._finish(tasks_by_key[key], future.result())  # a task's error is raised here
            self._memo[key] = outcome
            for run, level, position in waiting.pop(key):
                deliver(run, level, position, outcome)
        return [(run.first, run.second) for run in runs]


@dataclass
class Stage:
    """Tasks, and optionally what to run once they are all done (made from their outcomes)."""

    tasks: list[Task]
    then: Callable[[list[Outcome]], list[Task]] | None = None


@dataclass
class _StageRun:
    stage: Stage
    first: list[Outcome] = field(default_factory=list)
    second: list[Outcome] = field(default_factory=list)
    pending_first: list[Any] = field(default_factory=list)
    pending_second: list[Any] = field(default_factory=list)
    left: list[int] = field(default_factory=lambda: [0, 0])


def _guarded(task: Task) -> Outcome:
    try:
        return task_module.run(task)
    except Exception as error:
        raise TaskFailed(f"task {task.label} failed: {type(error).__name__}: {error}") from error
