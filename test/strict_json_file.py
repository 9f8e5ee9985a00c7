"""Read a JSON file as a strict parser does: NaN, Infinity and -Infinity are errors, not numbers."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def read_strict_json(path: Path) -> Any:
    def refuse(name: str) -> None:
        raise ValueError(f"{path} holds {name}, which is not JSON")

    return json.loads(path.read_text(encoding="utf-8"), parse_constant=refuse)


def assert_nothing_lost(recording: dict[str, Any], simulator_topics: tuple[str, ...]) -> None:
    """Every topic with one writer: the bag's count is the writer's own (sequence numbers); the
    simulator's topics: also the simulator's own count; the simulator finished."""
    assert recording["complete"], recording
    for topic, entry in recording["topics"].items():
        if topic == "/diagnostics":
            continue
        assert entry["by_sequence"] == entry["recorded"], (topic, entry)
        assert entry["lost"] == 0, (topic, entry)
    for topic in simulator_topics:
        entry = recording["topics"][topic]
        assert entry["by_simulator"] == entry["recorded"], (topic, entry)
    assert recording["simulator"]["phase"] == "finished"
