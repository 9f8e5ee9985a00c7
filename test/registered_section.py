"""A registered bench's BENCHMARKS.md section, rendered as `improper-ros bench` renders it, from a JSON a test wrote."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from improper_ros.experiments.benchmarks.document import section
from improper_ros.experiments.benchmarks.registry import BENCHES


def render_registered(json_path: str, data: dict[str, Any], root: Path) -> str:
    """Write `data` as the registered bench's `json_path` under `root`, then render that bench's section."""
    registered = next(b for b in BENCHES if b.json == json_path)
    (root / registered.json).parent.mkdir(parents=True, exist_ok=True)
    (root / registered.json).write_text(json.dumps(data))
    return "\n".join(section(registered, root))
