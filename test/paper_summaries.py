"""Helpers of the trial-engine tests: a summary without timings, the finished tasks in a trial cache."""

from __future__ import annotations

from pathlib import Path

from improper_ros.experiments.paper.pipeline import without_timings

__all__ = ["cached_tasks", "without_timings"]


def cached_tasks(cache: Path) -> int:
    """Finished tasks in a trial cache (not the temporary files of one being written)."""
    return sum(1 for p in cache.glob("*/*") if p.suffix in (".npz", ".json") and not p.name.startswith("."))
