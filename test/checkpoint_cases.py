"""Malformed mixer checkpoints for the checkpoint tests (imported by test_*checkpoint*.py).

`valid_checkpoint()` is what a learning mixer (controllers a, b; nac; 2 state values) saves
mid-batch. Each case rewrites it one way; `OURS_CASES` keep the format marker (the mixer moves the
file aside and starts fresh), `FOREIGN_CASES` are paths the mixer did not write (it refuses to
start and leaves them untouched).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from improper_ros.core.acil_variants import build_acil
from improper_ros.core.checkpoint import FORMAT_PREFIX, MAX_BYTES, save_checkpoint
from improper_ros.core.mixer_core import MixerCore

CONTROLLERS = ["a", "b"]


def valid_checkpoint(path: Path) -> dict:
    """A checkpoint of a nac mixer over a, b, with rows in progress; written to `path`, returned."""
    learner = build_acil("nac", 2, 2, {"critic_batch": 50, "actor_batch": 50})
    rng = np.random.default_rng(1)
    for _ in range(7):
        learner.observe(rng.normal(size=2), int(rng.integers(2)), float(rng.normal()), rng.normal(size=2))
    core = MixerCore(CONTROLLERS, learner, seed=2, command_timeout=1.0)
    payload = {**core.checkpoint("nac"), "saved_at": 1.0e9}
    save_checkpoint(path, payload)
    return json.loads(path.read_text())


def _edit(change: Callable[[dict], None]) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        payload = valid_checkpoint(path)
        change(payload)
        path.write_text(json.dumps(payload))  # allow_nan: NaN and Infinity as Python writes them

    return write


def _learner(key: str, value: object) -> Callable[[dict], None]:
    return lambda p: p["learner"].__setitem__(key, value)


def _top(key: str, value: object) -> Callable[[dict], None]:
    return lambda p: p.__setitem__(key, value)


def _row(index: int, value: object) -> Callable[[dict], None]:
    return lambda p: p["learner"]["rows"][0].__setitem__(index, value)


def _raw(text: bytes) -> Callable[[Path], None]:
    return lambda path: path.write_bytes(FORMAT_PREFIX + text)


def _huge(path: Path) -> None:
    """Larger than MAX_BYTES, sparse: costs no disk and must not be read."""
    path.write_bytes(FORMAT_PREFIX)
    os.truncate(path, MAX_BYTES + 1)


def _truncate(path: Path, size: int) -> None:
    valid_checkpoint(path)
    os.truncate(path, size)


def _delete(key: str) -> Callable[[dict], None]:
    return lambda p: p.pop(key)


# name -> writer; every one keeps the format marker, so the file is the mixer's own
OURS_CASES: dict[str, Callable[[Path], None]] = {
    "theta of the wrong length": _edit(_learner("theta", [1.0])),
    "NaN theta": _edit(_learner("theta", [float("nan"), 1.0])),
    "infinite theta": _edit(_learner("theta", [float("inf"), 1.0])),
    "theta of strings": _edit(_learner("theta", ["a", "b"])),
    "theta a number": _edit(_learner("theta", 5)),
    "tick Infinity": _edit(_top("tick", float("inf"))),
    "tick below -1": _edit(_top("tick", -2)),
    "tick a float": _edit(_top("tick", 1.5)),
    "tick a string": _edit(_top("tick", "12")),
    "ticks true": _edit(_top("ticks", True)),
    "rows a string": _edit(_learner("rows", "abc")),
    "row of two fields": _edit(_learner("rows", [[1, 2]])),
    "row naming controller 7": _edit(_row(1, 7)),
    "row state of another size": _edit(_row(0, [1.0, 2.0, 3.0])),
    "row NaN reward": _edit(_row(2, float("nan"))),
    "row done a string": _edit(_row(5, "yes")),
    "critic of the wrong length": _edit(_learner("w", [0.0])),
    "NaN critic": _edit(lambda p: p["learner"]["w"].__setitem__(0, float("nan"))),
    "unknown phase": _edit(_learner("phase", "bogus")),
    "rng garbage": _edit(_top("rng", {"bit_generator": "PCG64", "state": 5})),
    "rng a list": _edit(_top("rng", [1, 2])),
    "learner missing": _edit(_delete("learner")),
    "learner a list": _edit(_top("learner", [1, 2])),
    "nested garbage in an add-on": _edit(lambda p: p["learner"]["addons"].__setitem__("kesten", {"gain": [[[]]]})),
    "unknown learner field": _edit(_learner("surprise", 1)),
    "NaN output iterate": _edit(_learner("output_theta", [float("nan"), 1.0])),
    "saved_at a string": _edit(_top("saved_at", "yesterday")),
    "controllers of another mixer": _edit(_top("controllers", ["x", "y"])),
    "algorithm of another mixer": _edit(_top("algorithm", "exp3")),
    "truncated": lambda path: _truncate(path, 200),
    "not UTF-8": _raw(b', "learner": "\xff\xfe"}'),
    "nested 100000 deep (a JSON bomb)": _raw(b', "learner": ' + b"[" * 100_000 + b"]" * 100_000 + b"}"),
    "an integer of 5000 digits": _raw(b', "tick": ' + b"1" * 5000 + b"}"),
    "only the marker": _raw(b"}"),
    "larger than MAX_BYTES": _huge,
}
MISMATCH_CASES = ("controllers of another mixer", "algorithm of another mixer")


def _directory(path: Path) -> None:
    path.mkdir()
    (path / "notes.txt").write_text("a user's folder")


# name -> writer of something the mixer did not write
FOREIGN_CASES: dict[str, Callable[[Path], None]] = {
    "a directory": _directory,
    "a user's JSON": lambda path: path.write_text('{"x": 1}'),
    "an empty file": lambda path: path.write_bytes(b""),
    "binary garbage": lambda path: path.write_bytes(bytes(range(256)) * 4),
    "another program's format": lambda path: path.write_text('{"format": "someone/else", "learner": {}}'),
    "a fifo": lambda path: os.mkfifo(path),
}


def fingerprint(path: Path) -> str:
    """What is at `path`, to compare before and after: a folder's names and bytes, a fifo's kind, a
    file's sha256 (its inode, size and mtime when larger than 1 MB: a sparse MAX_BYTES file)."""
    if path.is_dir():
        return repr(sorted((p.name, p.read_bytes()) for p in path.iterdir()))
    if path.is_fifo():
        return "fifo"
    info = path.stat()
    if info.st_size > 2**20:
        return f"inode {info.st_ino} size {info.st_size} mtime {info.st_mtime_ns}"
    return hashlib.sha256(path.read_bytes()).hexdigest()
