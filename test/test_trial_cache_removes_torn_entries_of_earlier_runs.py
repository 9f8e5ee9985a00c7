"""A run killed while it wrote a cache entry leaves its `.partial-*` file behind; the next run's cache removes
such files when they are older than it, and leaves everything else: entries, other files, folders, and a
`.partial-*` file written since it opened (a run still writing it)."""

from __future__ import annotations

import os
import time
from pathlib import Path

from improper_ros.experiments.trials.cache import TrialCache
from improper_ros.experiments.trials.tasks import Outcome, call


def test_torn_entries_of_an_earlier_run_go_and_nothing_else(tmp_path: Path) -> None:
    first = TrialCache(tmp_path)
    task = call("improper_ros.experiments.trials.tasks:named", path="improper_ros.core:acil")
    first.put(task, Outcome({"kept": 1}, 0.5, 0.5))
    folder = first.folder
    torn = folder / ".partial-k2h1.npz"
    torn.write_bytes(b"PK\x03\x04")  # the start of an .npz, as a SIGKILL leaves it
    earlier = time.time() - 60.0
    os.utime(torn, (earlier, earlier))
    later = folder / ".partial-w9q3.json"  # written after the next run opened its cache
    later.write_text("{")
    os.utime(later, (time.time() + 60.0, time.time() + 60.0))
    keep = [folder / "notes.txt", folder / "x.partial-1.npz"]
    for path in keep:
        path.write_text("not the cache's")
    (folder / ".partial-folder").mkdir()
    assert torn.exists()

    second = TrialCache(tmp_path)
    assert second.removed_partial == [torn.name]
    assert not torn.exists()
    assert later.exists() and (folder / ".partial-folder").is_dir() and all(p.exists() for p in keep)
    assert second.get(task).value == {"kept": 1}  # the finished entry is still used
