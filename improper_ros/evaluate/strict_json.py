"""JSON that every parser reads: a number that is not finite is written as null.

`json.dumps` writes NaN and Infinity by default, which RFC 8259 does not allow
(JavaScript's JSON.parse, jq and `json.loads(..., parse_constant=...)` refuse
them). In the reports a missing value is null: a lap time when no lap was
completed, a rate over no time, a metric of an empty run. numpy scalars and
arrays become plain numbers and lists.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np


def strict(value: Any) -> Any:
    """`value` with every non-finite float replaced by None (recursively, numpy included)."""
    if isinstance(value, dict):
        return {key: strict(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [strict(item) for item in value]
    if isinstance(value, np.ndarray):
        return strict(value.tolist())
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


def dumps(value: Any, **options: Any) -> str:
    """json.dumps of strict(value); raises ValueError rather than write a NaN it missed."""
    return json.dumps(strict(value), allow_nan=False, **options)


def write_json(path: Path, value: Any, indent: int = 2) -> None:
    path.write_text(dumps(value, indent=indent) + "\n", encoding="utf-8")
