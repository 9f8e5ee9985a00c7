"""Comparing two `experiment paper` summaries: equal in everything but the timings and the engine's report."""

from __future__ import annotations

from typing import Any

TIMINGS = ("seconds", "cpu_seconds", "engine")


def without_timings(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if k not in TIMINGS}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value
