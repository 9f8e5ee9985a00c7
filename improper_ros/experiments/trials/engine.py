"""Run tasks in this process, on local worker processes or on a Dask cluster; results in task order.

Dask distributed is the engine (not Ray): its scheduler and workers are plain processes started by
one pip package, `dask scheduler` / `dask worker ADDRESS` on any host, and a worker that dies has its
tasks run again elsewhere by the scheduler itself (distributed.scheduler.allowed-failures). The
engine adds two things: a cache of finished tasks (so a restarted run does only what is missing)
and results in the order the tasks were given, so aggregation never depends on completion order.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

from tqdm import tqdm

from improper_ros.experiments.trials import tasks as task_module
from improper_ros.experiments.trials.cache import TrialCache, normalise
from improper_ros.experiments.trials.tasks import Outcome, Task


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
        self._client: Any = None
        self._cluster: Any = None

    def __enter__(self) -> Engine:
        if self.scheduler is not None or self.workers > 0:
            from distributed import Client, LocalCluster

            if self.scheduler is not None:
                self._client = Client(self.scheduler, set_as_default=True)
            else:
                # one single-threaded process per worker: the trials are pure-Python/numpy loops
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
        self.bar.total += len(tasks)
        self.bar.refresh()
        by_key: dict[str, list[int]] = {}  # the same task twice runs once
        for index, task in enumerate(tasks):
            by_key.setdefault(task.key(), []).append(index)
        done: dict[str, Outcome] = {}
        missing = []
        for key, indices in by_key.items():
            cached = self.cache.get(tasks[indices[0]]) if self.cache is not None else None
            if cached is None:
                missing.append((key, tasks[indices[0]]))
            else:
                done[key] = cached
                self.bar.update(len(indices))
        for key, outcome in self._compute(missing):
            task = tasks[by_key[key][0]]
            if task.kind == "call":
                outcome = Outcome(normalise(outcome.value), outcome.seconds, outcome.cpu_seconds)
            if self.cache is not None:
                self.cache.put(task, outcome)
            done[key] = outcome
            self.ran += 1
            self.bar.set_postfix_str(task.label, refresh=False)
            self.bar.update(len(by_key[key]))
        return [done[task.key()] for task in tasks]

    def _compute(self, pending: list[tuple[str, Task]]) -> Iterator[tuple[str, Outcome]]:
        if self._client is None:
            for key, task in pending:
                yield key, _guarded(task)
            return
        from distributed import as_completed

        futures = {self._client.submit(_guarded, task, key=f"{task.label}-{key}", pure=False): key
                   for key, task in pending}
        for future in as_completed(futures):
            yield futures[future], future.result()  # a task's error is raised here, naming the task


def _guarded(task: Task) -> Outcome:
    try:
        return task_module.run(task)
    except Exception as error:
        raise TaskFailed(f"task {task.label} failed: {type(error).__name__}: {error}") from error
