"""Finished trials on disk, so an interrupted run, restarted, runs only what is missing.

An entry's name is its task's content key under a folder named for the package's version and a
digest of its source: a code change starts a new folder instead of reusing results it might not
reproduce. Entries are written atomically (a temporary `.partial-*` file, then rename) and hold no pickles: a
value with a result class is an .npz of plain arrays, anything else JSON. A run killed while it wrote
leaves its temporary file behind: a cache opened later removes the `.partial-*` files older than
itself (never a file of another name). Every entry is validated before it is used;
one that does not validate is reported and recomputed, and left where it is. A value stored as
arrays (a task's `result` class) is rebuilt by that class's from_arrays, which validates it.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import tempfile
import time
import zipfile
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from improper_ros.experiments.trials.tasks import JSON, Outcome, Task, named

MARKER = "improper_ros trial cache 1"
PARTIAL = ".partial-"  # the prefix of an entry being written
_ENTRY_ARRAYS = {"marker", "key", "seconds", "cpu_seconds"}
_VALUE = "value."  # prefix of a value's own arrays in an .npz entry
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
        self.removed_partial = self._remove_partial(time.time())

    def _remove_partial(self, opened: float) -> list[str]:
        """Remove the torn entries an earlier run left (files named .partial-*, last written before `opened`)."""
        removed = []
        for path in self.folder.glob(f"{PARTIAL}*"):
            try:
                if path.is_file() and not path.is_symlink() and path.stat().st_mtime < opened:
                    path.unlink()
                    removed.append(path.name)
            except FileNotFoundError:  # its run finished it, or another cache removed it
                continue
        return sorted(removed)

    def _path(self, task: Task) -> Path:
        name = re.sub(r"[^A-Za-z0-9_.+-]", "_", task.label.replace("/", "-"))[:80]
        suffix = ".json" if task.result == JSON else ".npz"
        return self.folder / f"{name}-{task.key()}{suffix}"

    def get(self, task: Task) -> Outcome | None:
        path = self._path(task)
        if not path.is_file():
            return None
        try:
            if path.stat().st_size > MAX_ENTRY_BYTES:
                raise ValueError(f"{path.stat().st_size} bytes is more than a cache entry holds")
            outcome = _load_json(path, task) if task.result == JSON else _load_arrays(path, task)
        except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile, json.JSONDecodeError) as error:
            self.rejected.append(f"{path.name}: {error}")
            return None
        self.hits += 1
        return outcome

    def put(self, task: Task, outcome: Outcome) -> None:
        path = self._path(task)
        handle, temporary = tempfile.mkstemp(dir=self.folder, prefix=PARTIAL, suffix=path.suffix)
        try:
            with os.fdopen(handle, "wb") as stream:
                if task.result == JSON:
                    stream.write(json.dumps({"marker": MARKER, "key": task.key(), "value": outcome.value,
                                             "seconds": outcome.seconds, "cpu_seconds": outcome.cpu_seconds},
                                            default=_plain).encode())
                else:
                    arrays = {_VALUE + name: value for name, value in outcome.value.to_arrays().items()}
                    np.savez(stream, marker=np.array(MARKER), key=np.array(task.key()),
                             seconds=np.array(outcome.seconds), cpu_seconds=np.array(outcome.cpu_seconds), **arrays)
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise


def _load_json(path: Path, task: Task) -> Outcome:
    entry = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(entry, dict) or entry.get("marker") != MARKER or entry.get("key") != task.key():
        raise ValueError("not this task's cache entry")
    return Outcome(entry["value"], _seconds(entry["seconds"]), _seconds(entry["cpu_seconds"]))


def _load_arrays(path: Path, task: Task) -> Outcome:
    with np.load(path, allow_pickle=False) as entry:
        names = set(entry.files)
        if not names >= _ENTRY_ARRAYS or not all(n in _ENTRY_ARRAYS or n.startswith(_VALUE) for n in names):
            raise ValueError(f"arrays {sorted(names)} are not a cache entry's")
        if str(entry["marker"]) != MARKER or str(entry["key"]) != task.key():
            raise ValueError("not this task's cache entry")
        value = named(task.result).from_arrays({n[len(_VALUE):]: entry[n] for n in names if n.startswith(_VALUE)})
        return Outcome(value, _seconds(entry["seconds"]), _seconds(entry["cpu_seconds"]))


def _seconds(value: Any) -> float:
    seconds = float(value)
    if not math.isfinite(seconds) or seconds < 0:
        raise ValueError(f"timing {seconds} is not a duration")
    return seconds
