"""Atomic JSON checkpoints: write a temporary file, fsync, rename, fsync the folder.

A crash at any point leaves either the old checkpoint or the new one, never a
torn file: the payload only ever reaches the real name by an atomic rename of
a complete, fsynced file. Temporary files a crash left behind are never read
and are removed by the next save.

Every checkpoint starts with the bytes of FORMAT_PREFIX (`{"format": "improper_ros/checkpoint/1"`),
which is how a file is recognised as ours even when it is damaged after them. Only ours may be moved
aside (set_aside) or replaced; a path holding anything else (a folder, a fifo, a user's file) is
NotOurCheckpoint, and the mixer refuses to start on it. Files written before the marker existed
count as ours when they parse to an object with the mixer's fields. A file of ours that cannot be
used (not UTF-8, not JSON, nested deeper than the parser recurses, larger than MAX_BYTES) is
CheckpointError, so it can be moved aside and the mixer start fresh.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

FORMAT = "improper_ros/checkpoint/1"
FORMAT_PREFIX = json.dumps({"format": FORMAT})[:-1].encode()
# 256 MiB: far above a mixer's state (a whole_cycle batch of 10^5 rows is ~20 MB of JSON), and it
# bounds what a start-up reads into memory
MAX_BYTES = 256 * 2**20
# what a checkpoint from before the format marker holds (core.mixer_core.MixerCore.checkpoint)
_LEGACY_FIELDS = {"controllers", "algorithm", "learner", "rng", "tick", "ticks"}


class CheckpointError(Exception):
    """A checkpoint of ours exists but cannot be used."""


class NotOurCheckpoint(ValueError):
    """The path holds something the mixer did not write: never moved, renamed or overwritten."""


def _tmp_prefix(target: Path) -> str:
    return f".{target.name}.tmp-"


def save_checkpoint(path: str | os.PathLike, payload: dict[str, Any]) -> None:
    """Write payload atomically to path. NotOurCheckpoint, writing nothing, when path now holds what the
    mixer did not write (a folder, or a user's file put there while it ran); OSError when it cannot write."""
    target = Path(path)
    check_replaceable(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f"{_tmp_prefix(target)}{os.getpid()}")
    # serialise first: a payload that cannot be written must not leave a half file
    text = json.dumps({"format": FORMAT, **payload})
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


def check_replaceable(target: Path) -> None:
    """NotOurCheckpoint unless target is absent or ours (our format marker; or, read whole only then,
    a checkpoint from before the marker, or one of ours that is damaged)."""
    problem = foreign_path_problem(target)
    if problem is not None:
        raise NotOurCheckpoint(problem)
    try:
        with open(target, "rb") as f:
            if f.read(len(FORMAT_PREFIX)) == FORMAT_PREFIX:
                return
    except FileNotFoundError:
        return
    except OSError as error:
        raise NotOurCheckpoint(f"cannot be read ({error.strerror})") from None
    try:
        load_checkpoint(target)
    except CheckpointError:
        return


def foreign_path_problem(path: str | os.PathLike) -> str | None:
    """Why `path` cannot be a checkpoint of ours without reading it (None: absent or a regular file)."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return None
    except OSError as error:
        return f"cannot be read ({error.strerror})"
    if stat.S_ISDIR(mode):
        return "is a directory"
    if not stat.S_ISREG(mode):
        return "is not a regular file"
    return None


def _parse(data: bytes) -> Any:
    try:
        return json.loads(data.decode("utf-8"))
    except UnicodeDecodeError as error:
        raise CheckpointError(f"is not UTF-8 ({error.reason} at byte {error.start})") from None
    except RecursionError:
        raise CheckpointError("is nested too deeply to parse") from None
    except ValueError as error:  # JSONDecodeError, and ints longer than Python converts
        raise CheckpointError(f"is not JSON ({error})") from None


def load_checkpoint(path: str | os.PathLike) -> dict[str, Any] | None:
    """The saved payload (without its format field), None if there is none.

    NotOurCheckpoint for a path holding anything the mixer did not write, CheckpointError (the file is
    ours and may be moved aside) for one that cannot be read. The content is checked by
    core.checkpoint_schema.
    """
    target = Path(path)
    problem = foreign_path_problem(target)
    if problem is not None:
        raise NotOurCheckpoint(problem)
    try:
        with open(target, "rb") as f:
            # the size from the open file: a huge one is judged by its first bytes, never read whole
            too_large = os.fstat(f.fileno()).st_size > MAX_BYTES
            data = f.read(len(FORMAT_PREFIX) if too_large else MAX_BYTES)
    except FileNotFoundError:
        return None
    except OSError as error:
        raise NotOurCheckpoint(f"cannot be read ({error.strerror})") from None
    ours = data.startswith(FORMAT_PREFIX)
    if too_large:
        if ours:
            raise CheckpointError(f"is larger than {MAX_BYTES} bytes")
        raise NotOurCheckpoint("is not a checkpoint the mixer wrote (larger than any checkpoint)")
    try:
        payload = _parse(data)
    except CheckpointError:
        if ours:
            raise
        raise NotOurCheckpoint("is not a checkpoint the mixer wrote (not a JSON object)") from None
    legacy = isinstance(payload, dict) and "format" not in payload and payload.keys() >= _LEGACY_FIELDS
    if not (ours or legacy):
        raise NotOurCheckpoint(f"is not a checkpoint the mixer wrote (it does not start with {FORMAT_PREFIX.decode()})")
    if not isinstance(payload, dict) or payload.get("format", FORMAT) != FORMAT:
        raise CheckpointError("does not hold a checkpoint object")
    payload.pop("format", None)
    return payload


def set_aside(path: str | os.PathLike, reason: str = "corrupt") -> Path:
    """Rename an unusable checkpoint to <name>.<reason>-<n> so the next save cannot destroy it."""
    target = Path(path)
    n = 0
    while (aside := target.with_name(f"{target.name}.{reason}-{n}")).exists():
        n += 1
    os.replace(target, aside)
    return aside
