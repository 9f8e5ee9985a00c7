"""Did the bag lose anything? Per topic, the bag's count against what its publishers say they sent.

Two counts stand against the bag's own (bag_info, from the storage files):

- `by_sequence`: the recorder's accounting in metadata.yaml (bag/accounting.py): what the topic's
  DDS writer had published up to the newest message the recorder got. Loss at the start (before
  the recorder matched) or on the way shows here; None for a topic with several writers at once.
- `by_simulator`: the simulator's own count, from its last status on /diagnostics in the bag
  (nodes/publication_counts.py). It closes the end of the run, which sequence numbers cannot see.

`lost` per topic is the larger shortfall of the two (None when neither is known), and the run is
`complete` when every topic with a known count lost nothing and the simulator's status says it
finished. How a demo makes this exact is experiments/demos/graph_monitor.py; the rule for the end
of a run is there too.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from improper_ros.bag.accounting import PUBLISHED, SIMULATOR_STATUS, read_accounting
from improper_ros.bag.reader import bag_info, read_messages

RULE = ("counted: every message published from the simulator's first publication (un-paused once the "
        "recorder was ready) to its finish; /diagnostics is not counted (several writers); see "
        "experiments/demos/graph_monitor.py")


def diagnostic_entries(bag: Path | str) -> list[dict[str, str]]:
    """Every DiagnosticStatus of the bag's /diagnostics in order, as run_data keeps them: name,
    hardware_id, message and the values."""
    entries = []
    for message in read_messages(bag, ["/diagnostics"]):
        for status in message.message.status:
            entries.append({"name": status.name, "hardware_id": status.hardware_id, "message": status.message,
                            **{v.key: v.value for v in status.values}})
    return entries


def simulator_statuses(entries: list[dict[str, str]]) -> dict[str, dict[str, str]]:
    """The last simulator status per simulator node (hardware_id)."""
    return {entry.get("hardware_id", ""): entry for entry in entries if entry.get("name") == SIMULATOR_STATUS}


def _number(text: str | None) -> float | None:
    try:
        value = float(text) if text is not None else math.nan
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def recording_check(bag: Path | str, message_counts: dict[str, int] | None = None,
                    diagnostics: list[dict[str, str]] | None = None) -> dict[str, Any]:
    """{"topics": {topic: {recorded, by_sequence, by_simulator, lost}}, "simulator": {...} | None,
    "lost": total | None, "complete": bool, "rule": RULE}; strict-JSON values only.

    message_counts (per topic) and diagnostics (diagnostic_entries) are read from the bag unless a
    caller that read them already (run_data.load_run) passes them."""
    recorded = message_counts if message_counts is not None else {
        name: entry["count"] for name, entry in bag_info(bag)["topics"].items()}
    accounting = read_accounting(bag) or {}
    statuses = simulator_statuses(diagnostics if diagnostics is not None else diagnostic_entries(bag))
    sent: dict[str, int] = {}
    for values in statuses.values():
        for key, value in values.items():
            if key.startswith(PUBLISHED) and value.isdigit():
                sent[key.removeprefix(PUBLISHED)] = sent.get(key.removeprefix(PUBLISHED), 0) + int(value)
    topics = {}
    for name, count in sorted(recorded.items()):
        account = accounting.get(name, {})
        by_sequence = account.get("published") if account.get("missing") is not None else None
        by_simulator = sent.get(name) if name != "/diagnostics" else None
        known = [n for n in (by_sequence, by_simulator) if n is not None]
        topics[name] = {"recorded": count, "by_sequence": by_sequence, "by_simulator": by_simulator,
                        "lost": max(n - count for n in known) if known else None}
    simulator = None
    if len(statuses) == 1:
        (node, values), = statuses.items()
        sim_seconds, wall_seconds = _number(values.get("sim_seconds")), _number(values.get("wall_seconds"))
        simulator = {"node": node, "phase": values.get("phase"), "sim_seconds": sim_seconds,
                     "wall_seconds": wall_seconds,
                     "sim_per_wall": sim_seconds / wall_seconds if sim_seconds is not None and wall_seconds else None}
    losses = [entry["lost"] for entry in topics.values() if entry["lost"] is not None]
    finished = bool(statuses) and all(values.get("phase") == "finished" for values in statuses.values())
    return {"topics": topics, "simulator": simulator, "lost": sum(losses) if losses else None,
            "complete": finished and bool(losses) and not any(losses), "rule": RULE}
