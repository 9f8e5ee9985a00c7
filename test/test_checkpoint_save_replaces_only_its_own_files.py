"""save_checkpoint replaces only a checkpoint of ours: absent, ours, ours but damaged, or from before the
format marker. A user's file or a folder put at the path is NotOurCheckpoint, and nothing is written."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from improper_ros.core.checkpoint import FORMAT_PREFIX, NotOurCheckpoint, load_checkpoint, save_checkpoint

LEGACY = {"controllers": ["a"], "algorithm": "nac", "learner": {}, "rng": {}, "tick": 1, "ticks": 1}


@pytest.mark.parametrize("before", [None, "ours", "damaged", "legacy"])
def test_our_files_are_replaced(tmp_path: Path, before: str | None) -> None:
    path = tmp_path / "mixer.json"
    if before == "ours":
        save_checkpoint(path, {"n": 0})
    elif before == "damaged":
        path.write_bytes(FORMAT_PREFIX + b', "learner": {tr')
    elif before == "legacy":
        path.write_text(json.dumps(LEGACY))
    save_checkpoint(path, {"n": 1})
    assert load_checkpoint(path) == {"n": 1}
    assert sorted(os.listdir(tmp_path)) == ["mixer.json"]


@pytest.mark.parametrize("foreign", ["notes", "json", "folder"])
def test_what_the_mixer_did_not_write_is_never_replaced(tmp_path: Path, foreign: str) -> None:
    path = tmp_path / "mixer.json"
    save_checkpoint(path, {"n": 0})  # the same call replaces a file of ours
    path.unlink()
    if foreign == "folder":
        path.mkdir()
        (path / "inside").write_text("kept")
    else:
        path.write_text("my notes" if foreign == "notes" else json.dumps({"format": "theirs/1", "data": [1]}))
    before = {p.name: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    with pytest.raises(NotOurCheckpoint):
        save_checkpoint(path, {"n": 1})
    assert {p.name: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before
    assert path.is_dir() == (foreign == "folder")
