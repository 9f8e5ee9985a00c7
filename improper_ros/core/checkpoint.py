"""Atomic JSON checkpoints: write a temporary file, fsync, rename, fsync the folder.

A crash at any point leaves either the old checkpoint or the new one, never a
torn file: the payload only ever reaches the real name by an atomic rename of
a complete, fsynced file. Temporary files a crash left behind are never read
and are removed by the next save. A file that does not parse (damaged by
something else) is reported and moved aside, not silently overwritten.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any


class CheckpointError(Exception):
    """A checkpoint exists but cannot be used."""


def _tmp_prefix(target: Path) -> str:
    return f".{target.name}.tmp-"


def save_checkpoint(path: str | os.PathLike, payload: dict[str, Any]) -> None:
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f"{_tmp_prefix(target)}{os.getpid()}")
    # serialise first: a payload that cannot be written must not leave a half file
    text = json.dumps(payload)
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, target)
    fd = os.open(target.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    for leftover in target.parent.glob(f"{_tmp_prefix(target)}*"):
        # a crashed writer's partial file (another pid); ours was renamed away
        leftover.unlink(missing_ok=True)


def load_checkpoint(path: str | os.PathLike) -> dict[str, Any] | None:
    """The saved payload, None if there is none, CheckpointError if it is unreadable."""
    target = Path(path)
    if not target.exists():
        return None
    try:
        with open(target, encoding="utf-8") as f:
            payload = json.load(f)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise CheckpointError(f"checkpoint {target} is unreadable: {error}") from error
    if not isinstance(payload, dict):
        raise CheckpointError(f"checkpoint {target} does not hold an object")
    return payload


def set_aside(path: str | os.PathLike, reason: str = "corrupt") -> Path:
    """Rename an unusable checkpoint to <name>.<reason>-<n> so the next save cannot destroy it."""
    target = Path(path)
    n = 0
    while (aside := target.with_name(f"{target.name}.{reason}-{n}")).exists():
        n += 1
    os.replace(target, aside)
    return aside
