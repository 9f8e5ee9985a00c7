"""Finished trials on disk, so an interrupted run, restarted, runs only what is missing.

An entry's name is its task's content key under a folder named for the package's version and a
digest of its source: a code change starts a new folder instead of reusing results it might not
reproduce. Entries are written atomically (temporary file, then rename) and hold no pickles: a
Trial is an .npz of plain arrays, anything else JSON. Every entry is validated before it is used;
one that does not validate is reported and recomputed, and left where it is.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import tempfile
import zipfile
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from improper_ros.experiments.paper.runner import Trial
from improper_ros.experiments.trials.tasks import Outcome, Task

MARKER = "improper_ros trial cache 1"
_TRIAL_ARRAYS = {"marker", "key", "seed", "steps", "probabilities", "costs", "episodes", "seconds", "cpu_seconds"}
MAX_ENTRY_BYTES = 512 * 1024 * 1024  # a trial's arrays stay far below this; a bigger file is not ours


@lru_cache(maxsize=1)
def code_digest() -> str:
    """The package version and a digest of every .py file of the package: what makes a result reproducible."""
    root = Path(__file__).resolve().parents[2]
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    try:
        version = metadata.version("improper_ros")
    except metadata.PackageNotFoundError:
        version = "source"
    return f"{version}-{digest.hexdigest()[:12]}"


def normalise(value: Any) -> Any:
    """A call task's result as JSON gives it back, so a fresh result and a cached one are the same object."""
    return json.loads(json.dumps(value, default=_plain))


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON-able")


class TrialCache:
    """Content-keyed store of task outcomes under `folder` (created if missing)."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder) / code_digest()
        self.folder.mkdir(parents=True, exist_ok=True)
        self.hits = 0
        self.rejected: list[str] = []

    def _path(self, task: Task) -> Path:
        name = re.sub(r"[^A-Za-z0-9_.+-]", "_", task.label.replace("/", "-"))[:80]
        suffix = ".json" if task.kind == "call" else ".npz"
        return self.folder / f"{name}-{task.key()}{suffix}"

    def get(self, task: Task) -> Outcome | None:
        path = self._path(task)
        if not path.is_file():
            return None
        try:
            if path.stat().st_size > MAX_ENTRY_BYTES:
                raise ValueError(f"{path.stat().st_size} bytes is more than a cache entry holds")
            outcome = _load_json(path, task) if task.kind == "call" else _load_trial(path, task)
        except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile, json.JSONDecodeError) as error:
            self.rejected.append(f"{path.name}: {error}")
            return None
        self.hits += 1
        return outcome

    def put(self, task: Task, outcome: Outcome) -> None:
        path = self._path(task)
        handle, temporary = tempfile.mkstemp(dir=self.folder, prefix=".partial-", suffix=path.suffix)
        try:
            with os.fdopen(handle, "wb") as stream:
                if task.kind == "call":
                    stream.write(json.dumps({"marker": MARKER, "key": task.key(), "value": outcome.value,
                                             "seconds": outcome.seconds, "cpu_seconds": outcome.cpu_seconds},
                                            default=_plain).encode())
                else:
                    trial: Trial = outcome.value
                    np.savez(stream, marker=np.array(MARKER), key=np.array(task.key()), seed=np.array(trial.seed),
                             steps=np.asarray(trial.steps, dtype=np.int64),
                             probabilities=np.asarray(trial.probabilities, dtype=float),
                             costs=np.asarray(trial.costs, dtype=float), episodes=np.array(trial.episodes),
                             seconds=np.array(outcome.seconds), cpu_seconds=np.array(outcome.cpu_seconds))
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise


def _load_json(path: Path, task: Task) -> Outcome:
    entry = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(entry, dict) or entry.get("marker") != MARKER or entry.get("key") != task.key():
        raise ValueError("not this task's cache entry")
    return Outcome(entry["value"], _seconds(entry["seconds"]), _seconds(entry["cpu_seconds"]))


def _load_trial(path: Path, task: Task) -> Outcome:
    with np.load(path, allow_pickle=False) as entry:
        if set(entry.files) != _TRIAL_ARRAYS:
            raise ValueError(f"arrays {sorted(entry.files)} are not a trial's")
        if str(entry["marker"]) != MARKER or str(entry["key"]) != task.key():
            raise ValueError("not this task's cache entry")
        steps, probabilities, costs = entry["steps"], entry["probabilities"], entry["costs"]
        if steps.ndim != 1 or steps.dtype.kind != "i" or probabilities.ndim != 2 or len(probabilities) != len(steps):
            raise ValueError("checkpoints and probabilities do not match")
        if costs.ndim != 1 or not np.all(np.isfinite(probabilities)):
            raise ValueError("costs or probabilities are malformed")
        if int(entry["seed"]) != task.seed:
            raise ValueError("the seed is not this task's")
        trial = Trial(int(entry["seed"]), [int(s) for s in steps], probabilities.astype(float),
                      costs.astype(float), int(entry["episodes"]))
        return Outcome(trial, _seconds(entry["seconds"]), _seconds(entry["cpu_seconds"]))


def _seconds(value: Any) -> float:
    seconds = float(value)
    if not math.isfinite(seconds) or seconds < 0:
        raise ValueError(f"timing {seconds} is not a duration")
    return seconds
