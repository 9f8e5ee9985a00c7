"""Atomic JSON checkpoints: write a temporary file, fsync, rename, fsync the folder.

A crash at any point leaves either the old checkpoint or the new one, never a
torn file; a file that does not parse is reported, not silently replaced.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any


class CheckpointError(Exception):
    """A checkpoint exists but cannot be used."""


def save_checkpoint(path: str | os.PathLike, payload: dict[str, Any]) -> None:
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.tmp-{os.getpid()}")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(payload, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, target)
    fd = os.open(target.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def load_checkpoint(path: str | os.PathLike) -> dict[str, Any] | None:
    """The saved payload, None if there is none, CheckpointError if it is unreadable."""
    target = Path(path)
    if not target.exists():
        return None
    try:
        with open(target, encoding="utf-8") as f:
            payload = json.load(f)
    except (OSError, json.JSONDecodeError) as error:
        raise CheckpointError(f"checkpoint {target} is unreadable: {error}") from error
    if not isinstance(payload, dict):
        raise CheckpointError(f"checkpoint {target} does not hold an object")
    return payload
